// Closed-loop evaluation throughput (plex/eval/evaluator.h): env steps/s with batched
// inference, random weights, for num_envs 1/4/8 and threads 1/2 (env stepping threads and
// torch intra-op threads). Each run is one episode per env of --max-steps steps (a random
// policy never succeeds, so every episode runs to the horizon); goal frames are excluded.
// Usage: bench_eval [--config FILE] [--task T] [--max-steps N]
#include <torch/torch.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "plex/eval/evaluator.h"
#include "plex/models/process.h"
#include "plex/models/registry.h"

int main(int argc, char** argv) {
  plex::KeepFreedMemory();
  std::string config_path = PLEX_SOURCE_DIR "/experiments/configs/metaworld_cpu.yaml";
  std::string task = "door-lock";
  int max_steps = 100;
  CLI::App app{"closed-loop evaluation env steps/s with batched inference, over num_envs and threads"};
  app.option_defaults()->always_capture_default();
  app.add_option("--config", config_path, "model YAML (random weights)");
  app.add_option("--task", task, "task to evaluate on");
  app.add_option("--max-steps", max_steps, "steps per episode")->check(CLI::Range(1, 1 << 30));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  auto config = plex::models::LoadModelConfig(config_path);
  torch::manual_seed(0);
  auto model = plex::models::MakePolicy(config);
  std::printf("%s on %s, %d steps per episode, one episode per env\n",
              config_path.substr(config_path.find_last_of('/') + 1).c_str(), task.c_str(), max_steps);
  std::printf("%8s %7s %12s %14s\n", "num_envs", "threads", "env steps", "env steps/s");
  for (int threads : {1, 2}) {
    for (int num_envs : {1, 4, 8}) {
      plex::ConfigureProcess(threads);
      plex::eval::EvalConfig c;
      c.task = task;
      c.episodes = num_envs;
      c.num_envs = num_envs;
      c.threads = threads;
      c.max_steps = max_steps;
      c.goal_demos_count = 1;
      const auto r = plex::eval::Evaluate(model, c);
      std::printf("%8d %7d %12lld %14.1f\n", num_envs, threads, static_cast<long long>(r.env_steps),
                  r.env_steps_per_s());
      std::fflush(stdout);
    }
  }
  return 0;
}
