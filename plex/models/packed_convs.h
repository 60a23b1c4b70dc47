// Inference copies of a convolutional trunk's weights for oneDNN (the trunks in
// image_encoder.h use them whenever no gradient is wanted and every BatchNorm runs on its
// running statistics: deployment, evaluation, embedding caches, frozen encoders in PL).
//
// Why: LibTorch 1.13's conv2d reorders each weight into oneDNN's blocked layout on every call,
// runs BatchNorm as a separate pass, converts every activation back to NCHW, and at one
// 76x76 frame sends ResNet-18's 3x3 convolutions to im2col + BLAS. Here each BatchNorm is
// folded into the convolution before it, the folded weights are reordered once, and the
// activations stay in oneDNN's layout from the first convolution to the last. ResNet-18,
// one core (bench/bench_deploy.cc, docs/benchmarks.md): 10.5 -> 5.7 ms for one frame,
// 922 -> 713 ms for 256. Values equal the module path's to float rounding (the fold and
// oneDNN's summation order), not bit for bit.
//
// The copies follow the module: a snapshot is rebuilt when any source tensor (conv weight and
// bias, BatchNorm weight, bias, running mean and variance) was replaced or changed in place
// (its storage pointer or its autograd version counter moved), so an optimiser step,
// load_state_dict or ->to() is seen on the next forward.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

namespace plex::models {

// One convolution and the BatchNorm that follows it (null: none).
struct ConvBn {
  torch::nn::Conv2dImpl* conv = nullptr;
  torch::nn::BatchNorm2dImpl* bn = nullptr;
};

// Process-wide switch (default on), for A/B benches and tests: off sends every forward
// through the modules.
void SetPackedInference(bool on);
bool PackedInference();

class PackedConvs {
 public:
  // Folded, reordered weights of a layer list, in its order.
  struct Snapshot {
    std::vector<torch::Tensor> weight;  // oneDNN tensors, blocked [O,I,kh,kw]
    std::vector<torch::Tensor> bias;    // dense [O]
    std::vector<std::vector<int64_t>> stride, padding;
  };

  // Whether x [N,C,H,W] through `layers` may take the packed path: the switch is on, LibTorch
  // has oneDNN, x and the weights are CPU float32, no gradient is wanted (grad mode off, or
  // neither x nor any layer tensor requires grad), every BatchNorm is in eval mode, and the
  // convolutions are plain (groups 1, dilation 1, explicit zero padding).
  static bool Usable(const torch::Tensor& x, const std::vector<ConvBn>& layers);

  // The snapshot for `layers` (Usable must hold), rebuilt if any source tensor changed.
  // Thread-safe; the returned snapshot stays valid while the caller holds it.
  std::shared_ptr<const Snapshot> Get(const std::vector<ConvBn>& layers);

  // Layer i of `s` on a oneDNN tensor [N,C,H,W] -> oneDNN tensor [N,O,H',W'].
  static torch::Tensor Apply(const Snapshot& s, size_t i, const torch::Tensor& x);

 private:
  struct Key {
    const void* impl;
    const void* data;
    int64_t version;
    bool operator==(const Key& o) const { return impl == o.impl && data == o.data && version == o.version; }
  };
  static std::vector<Key> Keys(const std::vector<ConvBn>& layers);

  std::mutex mutex_;
  std::vector<Key> keys_;
  std::shared_ptr<const Snapshot> snapshot_;
};

}  // namespace plex::models
