// Training throughput per stage through plex::training::Trainer on real generated data:
// optimiser steps/s for EX (visuomotor play, grounded loss), PL with and without the
// embedding cache (video demos, future loss), FT (planner last block) and BC (everything).
// Usage: bench_training [--config RUN_MODEL.yaml] [--steps N] [--batch B] [--threads N]
//                       [--episodes N]
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "datasets/io/gen_data.h"
#include "plex/core/config.h"
#include "plex/models/freezing.h"
#include "plex/models/process.h"
#include "plex/training/trainer.h"

namespace {

namespace fs = std::filesystem;

struct Args {
  std::string config = std::string(PLEX_SOURCE_DIR) + "/experiments/configs/metaworld_cpu.yaml";
  int steps = 20, batch = 32, threads = 2, episodes = 4;
};

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"optimiser steps/s through the trainer per stage (EX, PL with and without the cache, FT, BC)"};
  app.option_defaults()->always_capture_default();
  app.add_option("--config", a.config, "model YAML");
  app.add_option("--steps", a.steps, "timed steps per stage (after 3 warm-up steps)")->check(CLI::Range(1, 1 << 30));
  app.add_option("--batch", a.batch, "windows per batch")->check(CLI::Range(1, 1 << 20));
  app.add_option("--threads", a.threads, "torch and OpenBLAS threads (train.threads)")->check(CLI::Range(1, 1024));
  app.add_option("--episodes", a.episodes, "generated episodes per task")->check(CLI::Range(1, 1 << 20));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  // the trainer makes no process settings: this program applies train.threads (plex/models/process.h)
  plex::ConfigureProcess(a.threads);
  const fs::path tmp = fs::temp_directory_path() / ("plex_bench_training_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  // a little real data: play on door-lock, video demos of two training tasks
  for (const auto& [kind, tasks] :
       std::vector<std::pair<std::string, std::string>>{{"play", "door-lock"}, {"video", "reach,push"}}) {
    plex::datasets::GenDataOptions o;
    o.tasks = tasks;
    o.kind = kind;
    o.episodes = a.episodes;
    o.out_dir = (tmp / kind).string();
    o.progress = false;
    plex::datasets::GenerateData(o);
  }
  const auto model = plex::models::LoadModelConfig(a.config);
  const int K = model.planner.context;
  std::printf("training steps/s, %s, batch %d, K %d, %d torch threads, %d steps per stage (after 3 warm-up steps)\n\n",
              a.config.c_str(), a.batch, K, a.threads, a.steps);
  std::printf(
      "| stage | data | embedding cache | trainable params | steps/s | ms/step |\n|---|---|---|---:|---:|---:|\n");
  struct Row {
    const char* stage;
    const char* kind;
    const char* modality;
    const char* cache;
  };
  std::string ex_ckpt;
  for (const Row& r :
       {Row{"ex", "play", "visuomotor", "off"}, Row{"pl", "video", "video", "off"}, Row{"pl", "video", "video", "on"},
        Row{"ft", "video", "full", "on"}, Row{"bc", "play", "full", "off"}}) {
    plex::training::RunConfig run;
    run.model = model;
    run.data.context = K;
    run.data.lookahead = model.lookahead;
    run.data.batch_size = a.batch;
    run.data.threads = 1;
    run.data.valid_fraction = 0;
    plex::datasets::DatasetConfig d;
    d.path = (tmp / r.kind).string();
    d.modality = r.modality;
    run.data.datasets = {d};
    run.train.stage = r.stage;
    run.train.tune = plex::training::StageTune(r.stage);
    run.train.iterations = 1;
    run.train.steps_per_iteration = a.steps + 3;
    run.train.valid_batches = 0;
    run.train.threads = a.threads;
    run.train.embedding_cache = r.cache;
    run.train.cache_dir = (tmp / "cache").string();
    if (std::string(r.stage) != "ex" && std::string(r.stage) != "bc") run.train.init = ex_ckpt;
    plex::training::TrainerOptions warm;
    warm.progress = false;
    warm.stop_after_steps = 3;
    const std::string dir = (tmp / (std::string(r.stage) + "_" + r.cache)).string();
    plex::training::Trainer(run, dir + "_warm", warm).Run();
    plex::training::TrainerOptions opt;
    opt.progress = false;
    plex::training::Trainer trainer(run, dir, opt);
    const auto res = trainer.Run();
    if (std::string(r.stage) == "ex") ex_ckpt = res.latest_checkpoint;
    const auto params = plex::models::ReportParameters(trainer.policy());
    std::printf("| %s | %s (%s) | %s | %lld | %.2f | %.0f |\n", r.stage, r.kind, r.modality, r.cache,
                static_cast<long long>(params.trainable), res.steps_per_s, 1000.0 / res.steps_per_s);
    std::fflush(stdout);
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return 0;
}
