// Batched matrix products of the attention ([..., M, K] x [..., K, N]) with one BLAS sgemm per
// slice called directly. Debian's LibTorch has no MKL, so torch's CPU bmm runs each slice
// through ATen (three selects and an addmm: ~5,400 ATen calls a paper-config FT step), and
// torch::matmul first copies 4-D operands that are views of transposed heads into contiguous
// 3-D ones. Here the slices are addressed through the operands' own strides (no copies), with
// the same sgemm, transposition flags and leading dimensions ATen passes for contiguous operands,
// so the values are torch's bit for bit (tests/models/batched_matmul_test.cc). CUDA, other
// dtypes, an MKL build or a BLAS without sgemm_ take torch::matmul.
#pragma once

#include <torch/torch.h>

namespace plex::models {

// a [S,M,K] or [S0,S1,M,K], b of the same leading sizes [...,K,N] -> [...,M,N] contiguous;
// differentiable in both (first order).
torch::Tensor BatchedMatmul(const torch::Tensor& a, const torch::Tensor& b);

// false: torch::matmul everywhere (A/B in benchmarks). Default true.
void SetFastBatchedMatmul(bool on);

// Whether the per-slice sgemm path exists in this build (a BLAS exporting sgemm_, LibTorch
// without MKL); false: BatchedMatmul is torch::matmul.
bool FastBatchedMatmulAvailable();

}  // namespace plex::models
