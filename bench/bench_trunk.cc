// How close the image trunk's training pass runs to this core's matrix-multiply speed: the
// SGEMM rate of a large square product (the peak a convolution can hope for), then the trunk's
// forward + backward over a batch of crops (an EX step of the paper's instance encodes
// 8 x 31 = 248 frames), its multiply-adds counted from the layers' shapes, as GFLOP/s and as a
// share of that peak. Backward counts the weight gradient of every convolution and the input
// gradient of all but the first (the images need none).
// Usage: bench_trunk [--trunk resnet18|light] [--frames N] [--crop S] [--threads T] [--steps N]
//                    [--channels-last]
#include <torch/torch.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "plex/models/image_encoder.h"
#include "plex/models/process.h"

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// multiply-adds per image of `conv` for a square input of side `s`; returns the output side
int64_t CountConv(const torch::nn::Conv2dImpl& conv, int64_t s, double* macs, double* first_macs = nullptr) {
  const auto& o = conv.options;
  const int64_t k = o.kernel_size()->at(0), stride = o.stride()->at(0);
  const int64_t pad = c10::get<torch::ExpandingArray<2>>(o.padding())->at(0);
  const int64_t out = (s + 2 * pad - k) / stride + 1;
  const double m = static_cast<double>(conv.weight.numel()) * out * out;
  *macs += m;
  if (first_macs) *first_macs = m;
  return out;
}

// forward multiply-adds per image and those of the first convolution
std::pair<double, double> TrunkMacs(torch::nn::Module& trunk, int64_t s) {
  double macs = 0, first = 0;
  if (auto* r = trunk.as<plex::models::ResNet18TrunkImpl>()) {
    s = CountConv(*r->conv1, s, &macs, &first);
    s = (s + 2 - 3) / 2 + 1;  // max pool 3x3 / 2
    for (const auto& layer : {r->layer1, r->layer2, r->layer3, r->layer4})
      for (const auto& m : *layer) {
        auto* b = m.ptr()->as<plex::models::BasicBlockImpl>();
        const int64_t in = s;
        s = CountConv(*b->conv1, in, &macs);
        CountConv(*b->conv2, s, &macs);
        if (b->downsample) CountConv(*b->downsample[0]->as<torch::nn::Conv2d>(), in, &macs);
      }
  } else if (auto* l = trunk.as<plex::models::LightTrunkImpl>()) {
    s = CountConv(*l->conv1, s, &macs, &first);
    for (const auto& c : {l->conv2, l->conv3, l->conv4}) s = CountConv(*c, s, &macs);
  }
  return {macs, first};
}

template <typename F>
double Best(int steps, F&& f) {
  f();  // warm-up: primitive creation and first allocations
  double best = 1e30;
  for (int i = 0; i < steps; ++i) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, Seconds(t0));
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  std::string trunk_name = "resnet18";
  int frames = 248, crop = 76, threads = 1, steps = 3;
  bool channels_last = false;
  CLI::App app{"SGEMM peak and the image trunk's forward + backward as a share of it"};
  app.option_defaults()->always_capture_default();
  app.add_option("--trunk", trunk_name, "resnet18 | light")->check(CLI::IsMember({"resnet18", "light"}));
  app.add_option("--frames", frames, "images per pass")->check(CLI::Range(1, 1 << 16));
  app.add_option("--crop", crop, "image side after cropping")->check(CLI::Range(8, 1024));
  app.add_option("--threads", threads, "torch and OpenBLAS threads")->check(CLI::Range(1, 1024));
  app.add_option("--steps", steps, "timed passes (best of; after one warm-up)")->check(CLI::Range(1, 1 << 20));
  app.add_flag("--channels-last", channels_last, "images and weights in NHWC");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  plex::ConfigureProcess(threads);
  torch::manual_seed(0);

  const int64_t n = 1024;
  auto a = torch::randn({n, n}), b = torch::randn({n, n});
  const double gemm_s = Best(std::max(steps, 5), [&] { torch::mm(a, b); });
  const double peak = 2.0 * n * n * n / gemm_s / 1e9;

  std::shared_ptr<torch::nn::Module> trunk;
  if (trunk_name == "resnet18")
    trunk = plex::models::ResNet18Trunk().ptr();
  else
    trunk = plex::models::LightTrunk(32).ptr();
  trunk->train();
  const auto fmt = channels_last ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
  {
    torch::NoGradGuard no_grad;
    for (auto& p : trunk->parameters())
      if (p.dim() == 4) p.set_data(p.contiguous(fmt));
  }
  auto x = torch::rand({frames, 3, crop, crop}).contiguous(fmt);
  auto forward = [&](const torch::Tensor& in) {
    if (auto* r = trunk->as<plex::models::ResNet18TrunkImpl>()) return r->forward(in);
    return trunk->as<plex::models::LightTrunkImpl>()->forward(in);
  };
  const double fwd_s = Best(steps, [&] {
    torch::NoGradGuard no_grad;
    forward(x);
  });
  const double train_s = Best(steps, [&] {
    for (auto& p : trunk->parameters()) p.mutable_grad() = torch::Tensor();
    forward(x).sum().backward();
  });
  const auto [macs, first] = TrunkMacs(*trunk, crop);
  const double fwd_flop = 2.0 * macs * frames, train_flop = 2.0 * (3.0 * macs - first) * frames;
  std::printf("SGEMM %lldx%lld, %d thread(s), OpenBLAS core %s: %.1f GFLOP/s\n", static_cast<long long>(n),
              static_cast<long long>(n), threads, plex::BlasCoreName().c_str(), peak);
  std::printf("%s trunk, %d frames of %dx%d%s: %.3f GMAC per frame\n", trunk_name.c_str(), frames, crop, crop,
              channels_last ? " (channels-last)" : "", macs / 1e9);
  std::printf("  forward            %8.1f ms  %6.1f GFLOP/s  %5.1f%% of SGEMM\n", 1e3 * fwd_s, fwd_flop / fwd_s / 1e9,
              100.0 * fwd_flop / fwd_s / 1e9 / peak);
  std::printf("  forward + backward %8.1f ms  %6.1f GFLOP/s  %5.1f%% of SGEMM\n", 1e3 * train_s,
              train_flop / train_s / 1e9, 100.0 * train_flop / train_s / 1e9 / peak);
  return 0;
}
