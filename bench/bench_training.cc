// Training throughput per stage through plex::training::Trainer on real generated data:
// optimiser steps/s for EX (visuomotor play, grounded loss), PL with and without the
// embedding cache (video demos, future loss), FT (planner last block) and BC (everything).
// ms/step is the sum of the step's phases (plex/core/phase_timer.h: data wait, forward,
// loss values, backward, optimiser), so run set-up, checkpoints and the loader's start are
// left out; --breakdown also prints every phase per stage (encoder, planner, executor,
// losses, cache reads, ...).
// Usage: bench_training [--config RUN_MODEL.yaml] [--steps N] [--batch B] [--threads N]
//                       [--episodes N] [--breakdown] [--only ex|pl|pl_cache|ft|bc [--trace FILE.json]]
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "datasets/io/gen_data.h"
#include "plex/core/config.h"
#include "plex/core/phase_timer.h"
#include "plex/models/batched_matmul.h"
#include "plex/models/dropout.h"
#include "plex/models/freezing.h"
#include "plex/models/packed_convs.h"
#include "plex/models/process.h"
#include "plex/training/trainer.h"

namespace {

namespace fs = std::filesystem;

struct Args {
  std::string config = std::string(PLEX_SOURCE_DIR) + "/experiments/configs/metaworld_cpu.yaml";
  int steps = 20, batch = 32, threads = 2, episodes = 4;
  bool breakdown = false;
  // A/B switches: the module trunk, torch's dropout draws, torch's batched matmul
  bool no_packed = false, torch_dropout = false, torch_bmm = false;
  std::string trace;  // chrome://tracing file of every torch op of the timed steps (one stage)
  std::string only;   // one stage row: ex | pl | pl_cache | ft | bc
};

// phases named "step.*" make up a training step; the others nest inside them or run on the loader's thread
double StepSeconds(const std::map<std::string, plex::PhaseTotal>& phases) {
  double s = 0;
  for (const auto& [name, t] : phases)
    if (name.rfind("step.", 0) == 0) s += t.seconds;
  return s;
}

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
  app.add_flag("--breakdown", a.breakdown, "also print ms per step of every phase, per stage");
  app.add_option("--only", a.only, "time one stage only")->check(CLI::IsMember({"ex", "pl", "pl_cache", "ft", "bc"}));
  app.add_option("--trace", a.trace,
                 "write the timed steps' torch ops as a chrome://tracing JSON (needs --only; the profiler slows "
                 "oneDNN convolutions several-fold: take op shares from it, times from --breakdown)")
      ->needs("--only");
  app.add_flag("--no-packed", a.no_packed, "frozen encoders through the modules, not the packed oneDNN trunk (A/B)");
  app.add_flag("--torch-dropout", a.torch_dropout, "dropout masks drawn by torch, not plex::models::Dropout (A/B)");
  app.add_flag("--torch-bmm", a.torch_bmm,
               "attention products by torch::matmul, not plex::models::BatchedMatmul (A/B)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  // the trainer makes no process settings: this program applies train.threads (plex/models/process.h)
  plex::ConfigureProcess(a.threads);
  plex::models::SetPackedInference(!a.no_packed);
  plex::models::SetFastDropout(!a.torch_dropout);
  plex::models::SetFastBatchedMatmul(!a.torch_bmm);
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
  std::vector<std::pair<std::string, std::pair<long, std::map<std::string, plex::PhaseTotal>>>> breakdown;
  for (const Row& r :
       {Row{"ex", "play", "visuomotor", "off"}, Row{"pl", "video", "video", "off"}, Row{"pl", "video", "video", "on"},
        Row{"ft", "video", "full", "on"}, Row{"bc", "play", "full", "off"}}) {
    const std::string stage = r.stage, row = stage + (stage == "pl" && std::string(r.cache) == "on" ? "_cache" : "");
    const bool timed = a.only.empty() || a.only == row;
    // PL and FT start from the EX checkpoint: --only pl|pl_cache|ft still trains EX first (one step, untimed)
    const bool init_only = !timed && stage == "ex" && a.only != "bc";
    if (!timed && !init_only) continue;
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
    if (stage != "ex" && stage != "bc") run.train.init = ex_ckpt;
    plex::training::TrainerOptions warm;
    warm.progress = false;
    warm.stop_after_steps = 3;
    const std::string dir = (tmp / (stage + "_" + r.cache)).string();
    if (init_only) {
      run.train.steps_per_iteration = 1;
      ex_ckpt = plex::training::Trainer(run, dir, warm).Run().latest_checkpoint;
      continue;
    }
    plex::training::Trainer(run, dir + "_warm", warm).Run();
    run.train.steps_per_iteration = a.steps;
    plex::training::TrainerOptions opt;
    opt.progress = false;
    plex::training::Trainer trainer(run, dir, opt);
    plex::EnablePhaseTimes(true);
    plex::training::TrainResult res;
    {
      std::unique_ptr<torch::autograd::profiler::RecordProfile> trace;
      if (!a.trace.empty()) trace = std::make_unique<torch::autograd::profiler::RecordProfile>(a.trace);
      res = trainer.Run();
    }
    const auto phases = plex::PhaseTimes();
    plex::EnablePhaseTimes(false);
    if (stage == "ex") ex_ckpt = res.latest_checkpoint;
    const auto params = plex::models::ReportParameters(trainer.policy());
    const long steps = phases.count("step.forward") ? phases.at("step.forward").calls : 0;
    const double ms = steps ? 1000.0 * StepSeconds(phases) / steps : NAN;
    std::printf("| %s | %s (%s) | %s | %lld | %.2f | %.1f |\n", r.stage, r.kind, r.modality, r.cache,
                static_cast<long long>(params.trainable), 1000.0 / ms, ms);
    std::fflush(stdout);
    breakdown.push_back({stage + ", cache " + r.cache, {steps, phases}});
  }
  if (a.breakdown) {
    std::printf("\nms per step by phase (phases nest: forward.* inside step.forward, data.* on the loader thread)\n\n");
    std::printf("| phase |");
    for (const auto& [name, p] : breakdown) std::printf(" %s |", name.c_str());
    std::printf("\n|---|");
    for (size_t i = 0; i < breakdown.size(); ++i) std::printf("---:|");
    std::printf("\n");
    std::set<std::string> names;
    for (const auto& [name, p] : breakdown)
      for (const auto& [phase, t] : p.second) names.insert(phase);
    for (const auto& phase : names) {
      std::printf("| %s |", phase.c_str());
      for (const auto& [name, p] : breakdown) {
        const auto it = p.second.find(phase);
        if (it == p.second.end())
          std::printf(" - |");
        else
          std::printf(" %.1f |", 1000.0 * it->second.seconds / p.first);
      }
      std::printf("\n");
    }
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return 0;
}
