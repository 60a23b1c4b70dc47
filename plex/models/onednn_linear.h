// y = x W^T + b through oneDNN's inner product instead of the BLAS, forward and backward, for
// float32 on CPU. On this project's machine OpenBLAS runs its AVX2 kernels (the workplace pins
// OPENBLAS_CORETYPE, because older builds miscompute on newer CPUs) while oneDNN picks its
// AVX-512 ones itself: the transformer's matrix products run ~1.6x faster (docs/benchmarks.md).
// Small products (under 2^22 multiply-adds) and anything else (CUDA, other dtypes, LibTorch
// without MKL-DNN) take torch's linear. The result is the same product summed in another
// order: equal to float rounding, not bit for bit.
#pragma once

#include <torch/torch.h>

namespace plex::models {

// x [...,K], weight [N,K], bias [N] or undefined -> [...,N]
torch::Tensor OnednnLinear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias = {});

}  // namespace plex::models
