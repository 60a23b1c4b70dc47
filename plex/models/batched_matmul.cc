#include "plex/models/batched_matmul.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <climits>

namespace plex::models {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

std::atomic<bool> g_fast{true};

// the Fortran BLAS entry point every BLAS exports (libtorch itself calls it)
using Sgemm = void (*)(const char*, const char*, const int*, const int*, const int*, const float*, const float*,
                       const int*, const float*, const int*, const float*, float*, const int*);

Sgemm FindSgemm() {
  static const Sgemm f = reinterpret_cast<Sgemm>(::dlsym(RTLD_DEFAULT, "sgemm_"));
  return f;
}

// How BLAS reads one [rows, cols] slice of `t` (column-major BLAS sees a row-major matrix as its
// transpose): 'N' for unit column stride (row-major), 'T' for unit row stride; false when
// neither holds (the caller copies). The size-1 cases follow ATen's addmm.
bool Layout(const torch::Tensor& t, int64_t rows, int64_t cols, char* flag, int64_t* ld) {
  const int64_t sr = t.stride(-2), sc = t.stride(-1);
  if (sc == 1 && (rows == 1 || sr >= std::max<int64_t>(1, cols))) {
    *flag = 'N';
    *ld = rows == 1 ? std::max<int64_t>(1, cols) : sr;
    return true;
  }
  if (sr == 1 && (cols == 1 || sc >= std::max<int64_t>(1, rows))) {
    *flag = 'T';
    *ld = cols == 1 ? std::max<int64_t>(1, rows) : sc;
    return true;
  }
  return false;
}

// out[i] = a[i] b[i] for every leading index i, one sgemm each
torch::Tensor Product(torch::Tensor a, torch::Tensor b) {
  const int64_t d = a.dim(), M = a.size(-2), K = a.size(-1), N = b.size(-1);
  char fa = 0, fb = 0;
  int64_t lda = 0, ldb = 0;
  if (!Layout(a, M, K, &fa, &lda)) {
    a = a.contiguous();
    Layout(a, M, K, &fa, &lda);
  }
  if (!Layout(b, K, N, &fb, &ldb)) {
    b = b.contiguous();
    Layout(b, K, N, &fb, &ldb);
  }
  auto sizes = a.sizes().vec();
  sizes.back() = N;
  auto out = torch::empty(sizes, a.options());  // [...,M,N]
  if (out.numel() == 0) return out;
  if (K == 0) return out.zero_();
  const int64_t S0 = a.size(0), S1 = d == 4 ? a.size(1) : 1;
  const int64_t a0 = a.stride(0), a1 = d == 4 ? a.stride(1) : 0, b0 = b.stride(0), b1 = d == 4 ? b.stride(1) : 0;
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  float* pc = out.data_ptr<float>();
  const int m = static_cast<int>(M), k = static_cast<int>(K), n = static_cast<int>(N);
  const int ia = static_cast<int>(lda), ib = static_cast<int>(ldb);
  const float one = 1, zero = 0;
  const Sgemm sgemm = FindSgemm();
  // C^T = B^T A^T in BLAS's column-major terms: the call ATen's addmm makes for a row-major result
  for (int64_t i = 0; i < S0; ++i)
    for (int64_t j = 0; j < S1; ++j)
      sgemm(&fb, &fa, &n, &m, &k, &one, pb + i * b0 + j * b1, &ib, pa + i * a0 + j * a1, &ia, &zero,
            pc + (i * S1 + j) * M * N, &n);
  return out;
}

class BatchedMatmulFn : public torch::autograd::Function<BatchedMatmulFn> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& a, const torch::Tensor& b) {
    ctx->save_for_backward({a, b});
    return Product(a, b);
  }
  // d(ab)/da = g b^T, d(ab)/db = a^T g: the products torch's BmmBackward0 forms
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& g = grads[0];
    torch::Tensor ga, gb;
    if (ctx->needs_input_grad(0)) ga = Product(g, saved[1].transpose(-1, -2));
    if (ctx->needs_input_grad(1)) gb = Product(saved[0].transpose(-1, -2), g);
    return {ga, gb};
  }
};

bool Fits(int64_t v) { return v <= INT_MAX; }

}  // namespace

torch::Tensor BatchedMatmul(const torch::Tensor& a, const torch::Tensor& b) {
  TORCH_CHECK((a.dim() == 3 || a.dim() == 4) && b.dim() == a.dim(), "BatchedMatmul: 3-D or 4-D operands, got ",
              a.sizes(), " and ", b.sizes());
  TORCH_CHECK(a.sizes().slice(0, a.dim() - 2) == b.sizes().slice(0, b.dim() - 2) && a.size(-1) == b.size(-2),
              "BatchedMatmul: cannot multiply ", a.sizes(), " by ", b.sizes());
  // torch's bmm sums products under 400 multiply-adds a slice in its own loop, not the BLAS: left
  // to it, so those stay bit for bit too (the backward's products have the same size)
  const bool large = a.size(-2) * a.size(-1) * b.size(-1) >= 400;
  const bool fast = g_fast.load(std::memory_order_relaxed) && large && !at::hasMKL() && a.device().is_cpu() &&
                    b.device().is_cpu() && a.scalar_type() == torch::kFloat && b.scalar_type() == torch::kFloat &&
                    !a.is_conj() && !b.is_conj() && Fits(a.size(-2)) && Fits(a.size(-1)) && Fits(b.size(-1)) &&
                    Fits(std::max({a.stride(-2), a.stride(-1), b.stride(-2), b.stride(-1)})) && FindSgemm();
  if (!fast) return torch::matmul(a, b);
  if (torch::GradMode::is_enabled() && (a.requires_grad() || b.requires_grad())) return BatchedMatmulFn::apply(a, b);
  return Product(a, b);
}

void SetFastBatchedMatmul(bool on) { g_fast.store(on); }

bool FastBatchedMatmulAvailable() { return !at::hasMKL() && FindSgemm() != nullptr; }

}  // namespace plex::models
