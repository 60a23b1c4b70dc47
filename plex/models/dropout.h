// Dropout that gives torch::dropout's CPU result bit for bit, up to 16x faster (AVX-512).
//
// Why: LibTorch 1.13 without MKL (Debian's) draws a CPU dropout mask one element at a time
// under the generator's lock: two mt19937 words per element, a 53-bit uniform, compared
// with 1 - p (at::bernoulli_distribution<double>). At the paper instance's shapes that was
// 10 ms of a 100 ms PL step and 34 ms of FT (bench_training --trace). Here the same words
// come from the same generator state in blocks (the mt19937 refill and tempering run as
// plain loops the compiler vectorises), the same comparison is made in integers, and the
// default generator is left exactly where torch would leave it: the masks, the values and
// every later draw are unchanged (tests/models/dropout_test.cc compares both, stream and
// state). Elsewhere (CUDA tensors, an MKL build whose bernoulli draws differently, other
// dtypes) it is torch::dropout itself.
#pragma once

#include <torch/torch.h>

namespace plex::models {

// What `torch::empty(shape, options).bernoulli_(1 - p).div_(1 - p)` returns: 0 or
// 1 / (1 - p) per element, drawn from the default CPU generator. p in [0, 1).
torch::Tensor DropoutNoise(c10::IntArrayRef shape, double p, const torch::TensorOptions& options);

// torch::dropout(x, p, train): x * DropoutNoise(x.sizes(), p) in training, x otherwise.
torch::Tensor Dropout(const torch::Tensor& x, double p, bool train);

// Whether DropoutNoise draws the mask itself for these options (else it calls torch).
bool FastDropoutApplies(const torch::TensorOptions& options);

// Process-wide switch (default on), for A/B benches: off sends every draw through torch.
void SetFastDropout(bool on);

}  // namespace plex::models
