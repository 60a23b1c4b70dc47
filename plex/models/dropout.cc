#include "plex/models/dropout.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Context.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

namespace plex::models {
namespace {

std::atomic<bool> g_fast{true};

// the three loops below are compiled for AVX-512, AVX2 and the baseline, chosen at load time
// (with -O3, plex/CMakeLists.txt: AVX-512 makes a 1.2M-element mask in 0.6 ms, torch 9.5 ms)
#define PLEX_KERNEL __attribute__((target_clones("avx512f", "avx2", "default")))

constexpr int kN = at::MERSENNE_STATE_N;  // 624
constexpr int kM = at::MERSENNE_STATE_M;  // 397

inline uint32_t Twist(uint32_t u, uint32_t v) {
  return (((u & at::UMASK) | (v & at::LMASK)) >> 1) ^ ((v & 1) ? at::MATRIX_A : 0);
}

// at::mt19937's next_state(): the same recurrence, written as index loops (no aliasing
// pointer walk) so they vectorise.
PLEX_KERNEL void Refill(uint32_t* s) {
  for (int j = 0; j < kN - kM; ++j) s[j] = s[j + kM] ^ Twist(s[j], s[j + 1]);
  for (int j = kN - kM; j < kN - 1; ++j) s[j] = s[j + kM - kN] ^ Twist(s[j], s[j + 1]);
  s[kN - 1] = s[kM - 1] ^ Twist(s[kN - 1], s[0]);
}

// n consecutive outputs of the engine `d`, advancing it exactly as n calls of
// at::mt19937::operator() would (its left_ / next_ bookkeeping included).
PLEX_KERNEL void Draw(at::mt19937_data_pod& d, uint32_t* out, int64_t n) {
  uint32_t* s = d.state_.data();
  while (n > 0) {
    if (d.left_ == 1) {  // the next call refills; afterwards left_ = 624, next_ = 1
      Refill(s);
      d.left_ = kN + 1;
      d.next_ = 0;
    }
    const int64_t k = std::min<int64_t>(n, d.left_ - 1);
    const uint32_t* src = s + d.next_;
    for (int64_t i = 0; i < k; ++i) {  // tempering
      uint32_t y = src[i];
      y ^= (y >> 11);
      y ^= (y << 7) & 0x9d2c5680u;
      y ^= (y << 15) & 0xefc60000u;
      y ^= (y >> 18);
      out[i] = y;
    }
    d.next_ += static_cast<uint32_t>(k);
    d.left_ -= static_cast<int>(k);
    out += k;
    n -= k;
  }
}

// out[i] = scale if the i-th 53-bit uniform is below keep, else 0: per element
// random64() = (first word << 32) | second word, masked to 53 bits (at::uniform_real_distribution<double>),
// and u * 2^-53 < keep  <=>  m < keep * 2^53 (exact: m < 2^53 and the scaling is by a power of 2).
PLEX_KERNEL void Fill(at::mt19937_data_pod& d, double keep, float scale, float* out, int64_t n) {
  const double t = std::ldexp(keep, 53);
  const uint64_t threshold = static_cast<uint64_t>(std::ceil(t));  // m < t  <=>  m < ceil(t) for integers m
  constexpr int64_t kChunk = 2048;
  uint32_t words[2 * kChunk];
  while (n > 0) {
    const int64_t m = std::min(n, kChunk);
    Draw(d, words, 2 * m);
    for (int64_t i = 0; i < m; ++i) {
      const uint64_t u = (static_cast<uint64_t>(words[2 * i] & 0x1FFFFFu) << 32) | words[2 * i + 1];
      out[i] = u < threshold ? scale : 0.0f;
    }
    out += m;
    n -= m;
  }
}

}  // namespace

bool FastDropoutApplies(const torch::TensorOptions& options) {
  // an MKL build draws bernoulli with MKL's VSL streams, not this way
  return g_fast.load() && options.device().is_cpu() && options.dtype() == torch::kFloat && !at::hasMKL();
}

void SetFastDropout(bool on) { g_fast.store(on); }

torch::Tensor DropoutNoise(c10::IntArrayRef shape, double p, const torch::TensorOptions& options) {
  TORCH_CHECK(p >= 0 && p < 1, "dropout probability must be in [0, 1), got ", p);
  if (!FastDropoutApplies(options)) return torch::empty(shape, options).bernoulli_(1 - p).div_(1 - p);
  auto noise = torch::empty(shape, options);
  // torch: bernoulli_(1 - p) gives 1.0f / 0.0f, then div_(1 - p) divides in float
  const float scale = 1.0f / static_cast<float>(1 - p);
  auto* gen = at::check_generator<at::CPUGeneratorImpl>(at::detail::getDefaultCPUGenerator());
  std::lock_guard<std::mutex> lock(gen->mutex_);
  auto engine = gen->engine();
  auto d = engine.data();
  Fill(d, 1 - p, scale, noise.data_ptr<float>(), noise.numel());
  engine.set_data(d);
  gen->set_engine(engine);
  return noise;
}

torch::Tensor Dropout(const torch::Tensor& x, double p, bool train) {
  if (p == 0 || !train || x.numel() == 0) return x;
  // torch's noise is empty_like(x): for a non-contiguous x its draws follow x's memory order
  if (p == 1 || !x.is_contiguous() || !FastDropoutApplies(x.options())) return torch::dropout(x, p, train);
  return x * DropoutNoise(x.sizes(), p, x.options());
}

}  // namespace plex::models
