// Milliseconds per action of the deployment API (plex/deploy/controller.h) with random weights:
// incremental (each new frame encoded once, the history's embeddings reused) against
// re-encoding all K frames every step (incremental: false, the reference evaluator's way),
// at 1 and 2 torch threads (--threads), for the paper's Meta-World instance (ResNet-18, h 256, K 30, one
// 84x84 camera) and the CPU-sized config. Timed once the window is full.
// Usage: bench_deploy [--steps N] [--threads T]... [--config FILE]... [--trace FILE.json]
#include <torch/torch.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "plex/core/phase_timer.h"
#include "plex/deploy/controller.h"
#include "plex/models/batched_matmul.h"
#include "plex/models/packed_convs.h"
#include "plex/models/process.h"
#include "plex/models/registry.h"

namespace {

plex::envs::Observation RandomObs(std::mt19937& rng, const plex::models::ModelConfig& c) {
  plex::envs::Observation o;
  for (size_t k = 0; k < c.obs.image.cameras.size(); ++k) {
    plex::envs::Image img;
    img.height = img.width = c.obs.image.image_size;
    img.rgb.resize(static_cast<size_t>(img.height) * img.width * 3);
    for (auto& b : img.rgb) b = static_cast<uint8_t>(rng());
    o.images.push_back(std::move(img));
  }
  o.proprio.assign(c.proprio_dim, 0.1);
  return o;
}

struct Timing {
  double median = 0, min = 0;  // wall ms per Act; on a shared machine the minimum is the least disturbed
  double cpu = 0;  // median process CPU ms per Act (all threads): what a quiet machine would take at 1 thread
  double encoder = 0, planner = 0, executor = 0;  // mean ms per Act in each (plex/core/phase_timer.h)
};

double CpuMs() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// ms per Act over `steps` steps, after filling the window (incremental) or 2 warm-ups
Timing MsPerAction(const std::shared_ptr<plex::models::PolicyImpl>& model, bool incremental, int steps,
                   const std::string& trace = "") {
  plex::deploy::ControllerOptions o;
  o.incremental = incremental;
  plex::deploy::Controller policy(model, o);
  std::mt19937 rng(0);
  const auto& c = model->config();
  policy.Reset(RandomObs(rng, c));
  std::vector<plex::envs::Observation> frames;
  for (int i = 0; i < 8; ++i) frames.push_back(RandomObs(rng, c));
  const int warm = incremental ? policy.context() : 2;  // re-encoding costs the same at any length
  for (int i = 0; i < warm; ++i) policy.Act(frames[i % frames.size()]);
  std::vector<double> ms, cpu;
  plex::EnablePhaseTimes(true);
  std::unique_ptr<torch::autograd::profiler::RecordProfile> profile;
  if (!trace.empty()) profile = std::make_unique<torch::autograd::profiler::RecordProfile>(trace);
  for (int i = 0; i < steps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = CpuMs();
    policy.Act(frames[i % frames.size()]);
    cpu.push_back(CpuMs() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  profile.reset();
  const auto phases = plex::PhaseTimes();
  plex::EnablePhaseTimes(false);
  auto phase_ms = [&](const char* name) {
    const auto it = phases.find(name);
    return it == phases.end() ? 0.0 : 1e3 * it->second.seconds / steps;
  };
  std::sort(ms.begin(), ms.end());
  std::sort(cpu.begin(), cpu.end());
  return {ms[ms.size() / 2],           ms.front(),
          cpu[cpu.size() / 2],         phase_ms("forward.encoder"),
          phase_ms("forward.planner"), phase_ms("forward.executor")};
}

}  // namespace

int main(int argc, char** argv) {
  plex::KeepFreedMemory();
  int steps = 20;
  std::vector<std::string> configs;
  std::vector<int> thread_counts{1, 2};
  std::string trace;
  CLI::App app{"ms per action of the deployment API: incremental embeddings vs re-encoding the window"};
  app.option_defaults()->always_capture_default();
  app.add_option("--steps", steps, "timed actions per setting (re-encoding: a quarter, at least 3)")
      ->check(CLI::Range(1, 1 << 30));
  app.add_option("--threads", thread_counts, "torch and OpenBLAS thread counts to time (repeatable)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--config", configs, "model YAML (repeatable; default: metaworld_paper.yaml and metaworld_cpu.yaml)");
  app.add_option("--trace", trace, "chrome://tracing JSON of the torch ops of the first incremental setting");
  bool no_packed = false, torch_bmm = false;
  app.add_flag("--no-packed", no_packed, "encode through the modules, not the packed oneDNN trunk (A/B)");
  app.add_flag("--torch-bmm", torch_bmm, "attention products by torch::matmul, not plex::models::BatchedMatmul (A/B)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  plex::models::SetPackedInference(!no_packed);
  plex::models::SetFastBatchedMatmul(!torch_bmm);
  if (configs.empty())
    configs = {PLEX_SOURCE_DIR "/experiments/configs/metaworld_paper.yaml",
               PLEX_SOURCE_DIR "/experiments/configs/metaworld_cpu.yaml"};
  std::printf("ms per action: wall median (wall min) [process CPU median]\n");
  std::printf("%-22s %3s %7s %34s %34s %8s %26s\n", "config", "K", "threads", "incremental", "re-encode K frames",
              "speedup", "incremental: enc/plan/exec");
  for (const auto& path : configs) {
    auto config = plex::models::LoadModelConfig(path);
    torch::manual_seed(0);
    auto model = plex::models::MakePolicy(config);  // random weights
    for (int threads : thread_counts) {
      plex::ConfigureProcess(threads);
      const Timing inc = MsPerAction(model, true, steps, trace);
      trace.clear();
      const Timing full = MsPerAction(model, false, std::max(3, steps / 4));
      std::printf("%-22s %3d %7d %12.2f (%8.2f) [%8.2f] %12.2f (%8.2f) [%8.2f] %7.1fx %8.2f /%7.2f /%7.2f\n",
                  path.substr(path.find_last_of('/') + 1).c_str(), config.planner.context, threads, inc.median, inc.min,
                  inc.cpu, full.median, full.min, full.cpu, full.median / inc.median, inc.encoder, inc.planner,
                  inc.executor);
      std::fflush(stdout);
    }
  }
  return 0;
}
