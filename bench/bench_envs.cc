// Environment throughput: env steps per second with and without 84x84 rendering, one env and
// several, for the scenes of the five target tasks (or --tasks). Prints a table.
//   bench_envs [--tasks a,b] [--steps N] [--envs N] [--size 84]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "envs/core/renderer.h"
#include "envs/registry.h"

namespace {

using plex::envs::EnvConfig;

// Runs `steps` expert steps (resetting at episode ends) in each of `n` envs, on `threads`
// threads; returns total env steps per second, resets included.
double Rate(const std::string& task, bool render, int size, int n, int threads, int steps) {
  std::vector<std::unique_ptr<plex::envs::Env>> envs;
  std::vector<std::unique_ptr<plex::envs::Expert>> experts;
  for (int i = 0; i < n; ++i) {
    EnvConfig c;
    c.task = task;
    c.render = render;
    c.image_size = size;
    envs.push_back(plex::envs::MakeEnv(c));
    experts.push_back(plex::envs::MakeExpert(task));
  }
  auto run = [&](int first, int last) {
    for (int i = first; i < last; ++i) {
      auto obs = envs[i]->Reset(i);
      for (int s = 0; s < steps; ++s) {
        auto r = envs[i]->Step(experts[i]->Act(obs));
        obs = (r.truncated || r.terminated) ? envs[i]->Reset(i + 1000 + s) : std::move(r.obs);
      }
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(run, t * n / threads, (t + 1) * n / threads);
  for (auto& t : pool) t.join();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return static_cast<double>(n) * steps / s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string tasks = "door-lock,door-unlock,hand-insert,bin-picking,box-close";
  int steps = 2000, envs = 4, size = 84;
  CLI::App app{"env steps/s with and without rendering, one env and several, per task scene"};
  app.option_defaults()->always_capture_default();
  app.add_option("--tasks", tasks, "comma-separated tasks or a suite name");
  app.add_option("--steps", steps, "expert steps per measurement (x5 without rendering)")
      ->check(CLI::Range(1, 1 << 30));
  app.add_option("--envs", envs, "envs of the xN columns")->check(CLI::Range(1, 4096));
  app.add_option("--size", size, "rendered image side in pixels")->check(CLI::Range(1, 4096));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf("env steps/s (expert actions, resets included), renderer %s, %dx%d, %d cores\n",
              plex::envs::Renderer::Backend(), size, size, cores);
  std::printf("%-14s %12s %12s %14s %14s\n", "task", "no render", "render", "render xN/1thr", "render xN/Nthr");
  for (const auto& task : plex::envs::ResolveTasks(tasks)) {
    const double plain = Rate(task, false, size, 1, 1, steps * 5);
    const double rendered = Rate(task, true, size, 1, 1, steps);
    const double many = Rate(task, true, size, envs, 1, steps / envs);
    const double parallel = Rate(task, true, size, envs, std::min(envs, cores), steps / envs);
    std::printf("%-14s %12.0f %12.0f %14.0f %14.0f\n", task.c_str(), plain, rendered, many, parallel);
    std::fflush(stdout);
  }
  std::printf("(N = %d envs; targets: >= 10000 without and >= 500 with 84x84 rendering on one core)\n", envs);
  return 0;
}
