#include "plex/models/action_head.h"

#include <cmath>

#include "plex/core/error.h"

namespace plex::models {
namespace {
using torch::indexing::Ellipsis;
using torch::indexing::Slice;

const double kHalfLog2Pi = 0.5 * std::log(2.0 * 3.14159265358979323846);  // log sqrt(2 pi)

// log N(x; mu, s) elementwise
torch::Tensor GaussianLogProb(const torch::Tensor& x, const torch::Tensor& mu, const torch::Tensor& s) {
  return -0.5 * ((x - mu) / s).pow(2) - s.log() - kHalfLog2Pi;
}

// sizes of `t` with the last dimension replaced by `last`
std::vector<int64_t> WithLast(const torch::Tensor& t, std::vector<int64_t> last) {
  auto sizes = t.sizes().vec();
  sizes.pop_back();
  sizes.insert(sizes.end(), last.begin(), last.end());
  return sizes;
}

// The gmm head's raw output split into its distribution parameters. Layout of the last
// dimension: M*a means | M*a scales | M logits (mode-major within each block).
struct GmmParams {
  torch::Tensor means;   // [...,M,a] tanh-squashed
  torch::Tensor scales;  // [...,M,a] softplus + min_std
  torch::Tensor logits;  // [...,M]
};

GmmParams SplitGmm(const torch::Tensor& raw, int64_t M, int64_t a, double min_std) {
  GmmParams p;
  p.means = raw.index({Ellipsis, Slice(0, M * a)}).reshape(WithLast(raw, {M, a})).tanh();  // [...,M,a]
  p.scales = torch::softplus(raw.index({Ellipsis, Slice(M * a, 2 * M * a)})).reshape(WithLast(raw, {M, a})) +
             min_std;                                                 // [...,M,a]
  p.logits = raw.index({Ellipsis, Slice(2 * M * a, 2 * M * a + M)});  // [...,M]
  return p;
}
}  // namespace

ActionHeadImpl::ActionHeadImpl(const ActionHeadConfig& c, int64_t hidden, int64_t action_dim) : c_(c), a_(action_dim) {
  if (c.kind != "deterministic" && c.kind != "gaussian" && c.kind != "gmm")
    throw UserError("action_head.kind: unknown head '" + c.kind + "' (valid: deterministic | gaussian | gmm)");
  TORCH_CHECK(c.hidden_layers >= 0 && c.modes >= 1 && c.min_std > 0,
              "action head: needs hidden_layers >= 0, modes >= 1, min_std > 0, got ", c.hidden_layers, ", ", c.modes,
              ", ", c.min_std);
  TORCH_CHECK(hidden >= 1 && action_dim >= 1, "action head: bad sizes hidden=", hidden, " action_dim=", action_dim);
  mlp = register_module("mlp", torch::nn::Sequential());
  for (int i = 0; i < c.hidden_layers; ++i) {  // Linear at mlp.<2i>, ReLU at mlp.<2i+1>
    mlp->push_back(torch::nn::Linear(hidden, hidden));
    mlp->push_back(torch::nn::ReLU());
  }
  out = register_module("out", torch::nn::Linear(hidden, raw_dim()));
}

int64_t ActionHeadImpl::raw_dim() const {
  if (c_.kind == "gaussian") return 2 * a_;
  if (c_.kind == "gmm") return c_.modes * (2 * a_ + 1);
  return a_;
}

torch::Tensor ActionHeadImpl::forward(const torch::Tensor& x) {
  // an empty Sequential refuses forward()
  auto h = mlp->is_empty() ? x : mlp->forward(x);  // [...,h]
  return out(h);                                   // [...,P]
}

torch::Tensor ActionHeadImpl::Loss(const torch::Tensor& raw, const torch::Tensor& target) const {
  TORCH_CHECK(raw.dim() >= 1 && raw.size(-1) == raw_dim(), "action head (", c_.kind, "): raw output must be [...,",
              raw_dim(), "], got ", raw.sizes());
  TORCH_CHECK(target.dim() == raw.dim() && target.size(-1) == a_ &&
                  target.sizes().slice(0, target.dim() - 1) == raw.sizes().slice(0, raw.dim() - 1),
              "action head: target must be ", torch::IntArrayRef(WithLast(raw, {a_})), ", got ", target.sizes());
  auto y = target.to(raw.dtype());
  if (c_.kind == "deterministic") return (raw.tanh() - y).pow(2).mean(-1);  // [...]
  if (c_.kind == "gaussian") {
    auto mean = raw.index({Ellipsis, Slice(0, a_)}).tanh();                             // [...,a]
    auto std = torch::softplus(raw.index({Ellipsis, Slice(a_, 2 * a_)})) + c_.min_std;  // [...,a]
    // per position: the reference broadcasts [B,K,a] against [B,K,1] here (a bug)
    return -GaussianLogProb(y, mean, std).mean(-1);  // [...]
  }
  auto p = SplitGmm(raw, c_.modes, a_, c_.min_std);
  auto comp = GaussianLogProb(y.unsqueeze(-2), p.means, p.scales).sum(-1);  // [...,M] log N_k(y)
  auto log_mix = torch::log_softmax(p.logits, -1) + comp;                   // [...,M]
  return -torch::logsumexp(log_mix, -1) / static_cast<double>(a_);          // [...]
}

torch::Tensor ActionHeadImpl::Mode(const torch::Tensor& raw) const {
  TORCH_CHECK(raw.dim() >= 1 && raw.size(-1) == raw_dim(), "action head (", c_.kind, "): raw output must be [...,",
              raw_dim(), "], got ", raw.sizes());
  if (c_.kind == "deterministic") return raw.tanh();                             // [...,a]
  if (c_.kind == "gaussian") return raw.index({Ellipsis, Slice(0, a_)}).tanh();  // [...,a]
  auto p = SplitGmm(raw, c_.modes, a_, c_.min_std);
  auto k = p.logits.argmax(-1, /*keepdim=*/true).unsqueeze(-1);  // [...,1,1] most likely component
  auto idx = k.expand(WithLast(p.logits, {1, a_}));              // [...,1,a]
  return p.means.gather(-2, idx).squeeze(-2);                    // [...,a]
}

torch::Tensor ActionHeadImpl::Sample(const torch::Tensor& raw, torch::Generator& gen) const {
  TORCH_CHECK(raw.dim() >= 1 && raw.size(-1) == raw_dim(), "action head (", c_.kind, "): raw output must be [...,",
              raw_dim(), "], got ", raw.sizes());
  if (c_.kind == "deterministic") return raw.tanh();  // [...,a]
  // noise is drawn on the generator's device, so a CPU generator also serves CUDA outputs
  auto noise = [&](const std::vector<int64_t>& sizes) {
    return torch::randn(sizes, gen, raw.options().device(gen.device())).to(raw.device());
  };
  torch::Tensor mean, std;
  if (c_.kind == "gaussian") {
    mean = raw.index({Ellipsis, Slice(0, a_)}).tanh();                             // [...,a]
    std = torch::softplus(raw.index({Ellipsis, Slice(a_, 2 * a_)})) + c_.min_std;  // [...,a]
  } else {
    auto p = SplitGmm(raw, c_.modes, a_, c_.min_std);
    const int64_t M = c_.modes;
    auto probs = torch::softmax(p.logits.reshape({-1, M}), -1).to(gen.device());         // [N,M]
    auto k = torch::multinomial(probs, 1, /*replacement=*/false, gen).to(raw.device());  // [N,1]
    auto idx = k.view(WithLast(p.logits, {1, 1})).expand(WithLast(p.logits, {1, a_}));   // [...,1,a]
    mean = p.means.gather(-2, idx).squeeze(-2);                                          // [...,a]
    std = p.scales.gather(-2, idx).squeeze(-2);                                          // [...,a]
  }
  auto x = mean + std * noise(mean.sizes().vec());  // [...,a]
  return x.clamp(-1.0, 1.0);
}

torch::Tensor MaskedMean(const torch::Tensor& per_position, const torch::Tensor& mask, torch::Tensor* positions) {
  TORCH_CHECK(per_position.sizes() == mask.sizes(), "MaskedMean: per-position loss ", per_position.sizes(),
              " and mask ", mask.sizes(), " must have the same shape [B,T]");
  auto m = mask.to(per_position.dtype());  // [B,T]
  auto total = m.sum();
  if (positions) *positions = total.detach();
  // all padding: the numerator is 0 (and keeps the graph), so divide by 1
  auto denom = torch::where(total > 0, total, torch::ones_like(total));
  return (per_position * m).sum() / denom;
}

}  // namespace plex::models
