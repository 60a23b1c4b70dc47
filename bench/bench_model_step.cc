// Forward + backward time per PLEX training step (all three losses, AdamW step excluded)
// for the paper's Meta-World instance (batch 8, K 30, ResNet-18, one 84x84 camera) and for
// the CPU-sized config. Usage: bench_model_step [--steps N] [--threads T] [--config FILE]...
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "plex/models/plex_model.h"
#include "plex/models/registry.h"
#include "plex/models/synthetic.h"

namespace {

void Bench(const std::string& path, int batch, int steps) {
  auto config = plex::models::LoadModelConfig(path);
  auto policy = plex::models::MakePolicy(config);
  policy->train();
  auto data = plex::models::SyntheticBatch(config, batch, 0);
  std::vector<double> ms;
  for (int s = 0; s < steps + 1; ++s) {  // first step is warm-up
    const auto t0 = std::chrono::steady_clock::now();
    policy->zero_grad();
    policy->Forward(data, plex::models::LossWeights{}).losses.at("total").backward();
    const double t = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (s > 0) ms.push_back(t);
  }
  std::sort(ms.begin(), ms.end());
  // share of the image encoder: its forward + backward on the same B*(T+1) images
  double enc_ms = 0;
  if (auto plex = std::dynamic_pointer_cast<plex::models::PlexModelImpl>(policy)) {
    std::vector<double> e;
    for (int s = 0; s < steps; ++s) {
      const auto t0 = std::chrono::steady_clock::now();
      policy->zero_grad();
      auto f = plex->EncodeObservations(data.obs, batch, data.length());
      plex::models::TensorMap goal;
      for (const auto& [k, v] : data.goal) goal[k] = v.unsqueeze(1);
      (f.sum() + plex->EncodeObservations(goal, batch, 1).sum()).backward();
      e.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(e.begin(), e.end());
    enc_ms = e[e.size() / 2];
  }
  std::printf(
      "%-30s batch %2d  K %2d  threads %d  fwd+bwd per step: median %8.1f ms  min %8.1f ms"
      "  (image encoder alone %8.1f ms; %d steps)\n",
      path.substr(path.find_last_of('/') + 1).c_str(), batch, config.planner.context, torch::get_num_threads(),
      ms[ms.size() / 2], ms.front(), enc_ms, steps);
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 3, threads = 1;
  std::vector<std::string> configs;
  CLI::App app{"forward + backward time per PLEX training step (synthetic batch of 8, AdamW step excluded)"};
  app.option_defaults()->always_capture_default();
  app.add_option("--steps", steps, "timed steps per config (after one warm-up step)")->check(CLI::Range(1, 1 << 30));
  app.add_option("--threads", threads, "torch intra-op threads")->check(CLI::Range(1, 1024));
  app.add_option("--config", configs, "model YAML (repeatable; default: metaworld_paper.yaml and metaworld_cpu.yaml)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  torch::set_num_threads(threads);  // torch's threads only, as the figures in docs/benchmarks.md were taken
  if (configs.empty()) {
    const std::string dir = std::string(PLEX_SOURCE_DIR) + "/experiments/configs/";
    configs = {dir + "metaworld_paper.yaml", dir + "metaworld_cpu.yaml"};
  }
  for (const auto& c : configs) Bench(c, 8, steps);
  return 0;
}
