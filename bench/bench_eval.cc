// Closed-loop evaluation throughput (plex/eval/evaluator.h): env steps/s with batched
// inference, random weights, for num_envs 1/4/8 and threads 1/2 (env stepping threads and
// torch intra-op threads). Each run is one episode per env of --max-steps steps (a random
// policy never succeeds, so every episode runs to the horizon); goal frames are excluded.
// Usage: bench_eval [--config FILE] [--task T] [--max-steps N]
#include <torch/torch.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "plex/core/runtime.h"
#include "plex/eval/evaluator.h"
#include "plex/models/registry.h"

int main(int argc, char** argv) {
  plex::KeepFreedMemory();
  std::string config_path = PLEX_SOURCE_DIR "/experiments/configs/metaworld_cpu.yaml";
  std::string task = "door-lock";
  int max_steps = 100;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--config") && i + 1 < argc)
      config_path = argv[++i];
    else if (!std::strcmp(argv[i], "--task") && i + 1 < argc)
      task = argv[++i];
    else if (!std::strcmp(argv[i], "--max-steps") && i + 1 < argc)
      max_steps = std::atoi(argv[++i]);
  }
  auto config = plex::models::LoadModelConfig(config_path);
  torch::manual_seed(0);
  auto model = plex::models::MakePolicy(config);
  std::printf("%s on %s, %d steps per episode, one episode per env\n",
              config_path.substr(config_path.find_last_of('/') + 1).c_str(), task.c_str(), max_steps);
  std::printf("%8s %7s %12s %14s\n", "num_envs", "threads", "env steps", "env steps/s");
  for (int threads : {1, 2}) {
    for (int num_envs : {1, 4, 8}) {
      torch::set_num_threads(threads);
      plex::SetBlasThreads(threads);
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
