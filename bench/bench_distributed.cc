// Data-parallel scaling of the trainer: EX steps on real generated data at 1, 2, ... local
// processes (Gloo over loopback, `plex train --nproc` style), with the same global batch.
// Prints per step: time, all-reduce time (as the trainer sees it, waiting for the slower rank
// included, and the same bytes alone after a barrier), bytes all-reduced, and the scaling
// efficiency (throughput at N processes over N times the one-process throughput).
// Usage: bench_distributed [--config MODEL.yaml] [--procs 1,2] [--steps N] [--batch B]
//                          [--threads N] [--episodes N]
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "datasets/io/gen_data.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/distributed/group.h"
#include "plex/distributed/launch.h"
#include "plex/models/process.h"
#include "plex/training/trainer.h"

namespace {

namespace fs = std::filesystem;

struct Args {
  std::string config = std::string(PLEX_SOURCE_DIR) + "/experiments/configs/metaworld_cpu.yaml";
  std::vector<int> procs{1, 2};
  int steps = 10, batch = 32, threads = 1, episodes = 4;
  std::string worker_data, worker_out;  // internal: this process is one rank of a measurement
};

// One rank: 3 warm-up steps, then `steps` timed ones; rank 0 writes the figures to `out`.
int Worker(const Args& a) {
  plex::ConfigureProcess(a.threads);
  plex::training::RunConfig run;
  run.model = plex::models::LoadModelConfig(a.config);
  run.data.context = run.model.planner.context;
  run.data.lookahead = run.model.lookahead;
  run.data.batch_size = a.batch;
  run.data.threads = 1;
  run.data.valid_fraction = 0;
  plex::datasets::DatasetConfig d;
  d.path = a.worker_data;
  d.modality = "visuomotor";
  run.data.datasets = {d};
  run.train.stage = "ex";
  run.train.tune = plex::training::StageTune("ex");
  run.train.iterations = 1;
  run.train.valid_batches = 0;
  run.train.save_iterations = false;
  run.train.threads = a.threads;
  run.train.distributed.timeout_s = 1800;  // a paper-sized step on a loaded machine
  auto group = plex::distributed::JoinFromEnvironment(run.train.distributed, run.train.device);
  plex::training::TrainerOptions opt;
  opt.progress = false;
  opt.group = group;
  run.train.steps_per_iteration = 3;
  plex::training::Trainer(run, a.worker_out + "/warm", opt).Run();
  run.train.steps_per_iteration = a.steps;
  plex::training::Trainer trainer(run, a.worker_out + "/timed", opt);
  const auto r = trainer.Run();
  // the transfer alone: the same bytes after a barrier, so no rank waits for a slower one
  double alone_ms = 0;
  if (group) {
    auto buf = torch::ones({std::max<int64_t>(1, r.allreduce_bytes / a.steps / 4)});
    std::vector<double> ms;
    for (int i = 0; i < 5; ++i) {
      group->Barrier();
      const auto t0 = std::chrono::steady_clock::now();
      group->AllReduceSum({buf});
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    alone_ms = ms[ms.size() / 2];
  }
  if (group && group->rank() != 0) return 0;
  const double step_s = 1.0 / r.steps_per_s;
  nlohmann::json j = {{"processes", r.world_size},
                      {"step_ms", 1000 * step_s},
                      {"allreduce_ms", 1000 * r.allreduce_s / a.steps},
                      {"allreduce_alone_ms", alone_ms},
                      {"allreduce_bytes_per_step", r.allreduce_bytes / a.steps},
                      {"samples_per_s", a.batch * r.steps_per_s}};
  plex::WriteFileAtomic(a.worker_out + "/figures.json", j.dump() + "\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{
      "data-parallel EX steps at 1, 2, ... local processes (Gloo): step and all-reduce time, bytes, efficiency"};
  app.option_defaults()->always_capture_default();
  app.add_option("--config", a.config, "model YAML");
  app.add_option("--procs", a.procs, "process counts to measure")->delimiter(',')->check(CLI::Range(1, 64));
  app.add_option("--steps", a.steps, "timed steps (after 3 warm-up steps)")->check(CLI::Range(1, 1 << 30));
  app.add_option("--batch", a.batch, "global batch (split over the processes)")->check(CLI::Range(1, 1 << 20));
  app.add_option("--threads", a.threads, "torch and OpenBLAS threads per process")->check(CLI::Range(1, 1024));
  app.add_option("--episodes", a.episodes, "generated episodes")->check(CLI::Range(1, 1 << 20));
  app.add_option("--worker-data", a.worker_data)->group("");
  app.add_option("--worker-out", a.worker_out)->group("");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (!a.worker_out.empty()) return Worker(a);
    const fs::path tmp = fs::temp_directory_path() / ("plex_bench_distributed_" + std::to_string(::getpid()));
    fs::create_directories(tmp);
    plex::datasets::GenDataOptions o;
    o.tasks = "door-lock";
    o.kind = "play";
    o.episodes = a.episodes;
    o.out_dir = (tmp / "play").string();
    o.progress = false;
    plex::datasets::GenerateData(o);
    std::printf("data-parallel EX steps, %s, global batch %d, %d thread(s) per process, %d timed steps\n\n",
                a.config.c_str(), a.batch, a.threads, a.steps);
    std::printf(
        "| processes | batch per process | ms/step | all-reduce ms/step (with waiting) | all-reduce alone ms | MB "
        "all-reduced/step | samples/s | scaling efficiency |\n|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    const auto self = plex::distributed::OwnCommandLine().at(0);
    double one = 0;
    for (int n : a.procs) {
      if (a.batch % n != 0)
        throw plex::UserError("--batch " + std::to_string(a.batch) + " is not a multiple of " + std::to_string(n));
      const std::string out = (tmp / ("n" + std::to_string(n))).string();
      std::vector<std::string> cmd{self,
                                   "--config",
                                   a.config,
                                   "--steps",
                                   std::to_string(a.steps),
                                   "--batch",
                                   std::to_string(a.batch),
                                   "--threads",
                                   std::to_string(a.threads),
                                   "--worker-data",
                                   (tmp / "play").string(),
                                   "--worker-out",
                                   out};
      const int rc = plex::distributed::LaunchLocal(n, cmd);
      if (rc != 0)
        throw plex::UserError(std::to_string(n) + " processes: a rank failed (status " + std::to_string(rc) + ")");
      const auto j = nlohmann::json::parse(plex::ReadFile(out + "/figures.json"));
      const double sps = j.at("samples_per_s").get<double>();
      if (n == 1) one = sps;
      const std::string eff = one > 0 ? std::to_string(static_cast<int>(100 * sps / (n * one) + 0.5)) + "%" : "-";
      std::printf("| %d | %d | %.0f | %.1f | %.1f | %.2f | %.1f | %s |\n", n, a.batch / n,
                  j.at("step_ms").get<double>(), j.at("allreduce_ms").get<double>(),
                  j.at("allreduce_alone_ms").get<double>(), j.at("allreduce_bytes_per_step").get<double>() / 1e6, sps,
                  eff.c_str());
      std::fflush(stdout);
    }
    std::error_code ec;
    fs::remove_all(tmp, ec);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_distributed: %s\n", plex::DescribeError(e).c_str());
    return 2;
  }
}
