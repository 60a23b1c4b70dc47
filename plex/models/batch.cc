#include "plex/models/batch.h"

namespace plex::models {

Batch Batch::to(const torch::Device& device) const {
  auto mv = [&](const torch::Tensor& t) { return t.defined() ? t.to(device) : t; };
  Batch b;
  for (const auto& [k, v] : obs) b.obs[k] = mv(v);
  for (const auto& [k, v] : goal) b.goal[k] = mv(v);
  b.proprio = mv(proprio);
  b.actions = mv(actions);
  b.returns = mv(returns);
  b.mask = mv(mask);
  b.timesteps = mv(timesteps);
  b.action_valid = mv(action_valid);
  return b;
}

torch::Tensor Batch::ActionLossMask() const {
  if (!action_valid.defined()) return mask;
  TORCH_CHECK(action_valid.dim() == 1 && action_valid.size(0) == mask.size(0), "batch: action_valid must be [",
              mask.size(0), "], got ", action_valid.sizes());
  return mask * action_valid.to(mask.dtype()).unsqueeze(1);  // [B,T]
}

}  // namespace plex::models

namespace plex::models {

Batch PadWindow(const Batch& w, int64_t context) {
  const int64_t T = w.length();
  using torch::indexing::Slice;
  auto fit = [&](const torch::Tensor& t) -> torch::Tensor {
    if (!t.defined()) return t;
    if (T >= context) return t.index({Slice(), Slice(T - context, T)});
    auto sizes = t.sizes().vec();
    sizes[1] = context - T;
    return torch::cat({torch::zeros(sizes, t.options()), t}, 1);
  };
  Batch b;
  for (const auto& [k, v] : w.obs) b.obs[k] = fit(v);
  b.goal = w.goal;
  b.proprio = fit(w.proprio);
  b.actions = fit(w.actions);
  b.returns = fit(w.returns);
  b.mask = fit(w.mask);
  b.timesteps = fit(w.timesteps);
  return b;
}

}  // namespace plex::models

namespace plex::models {

torch::Tensor TileOverTime(const torch::Tensor& p, int64_t B, int64_t T) {
  return p.view({1, 1, -1}).expand({B, T, p.size(0)});  // [B,T,h]
}

void CheckBatchTensor(const torch::Tensor& t, torch::IntArrayRef want, const std::string& what) {
  TORCH_CHECK(t.defined(), what, " is missing (expected ", want, ")");
  TORCH_CHECK(t.sizes() == want, what, " must be ", want, ", got ", t.sizes());
}

TensorMap FoldTime(const TensorMap& obs, int64_t B, int64_t T, const std::string& model) {
  TensorMap flat;
  for (const auto& [k, v] : obs) {
    TORCH_CHECK(v.dim() >= 3 && v.size(0) == B && v.size(1) == T, model, " batch: obs '", k, "' must start with [B=", B,
                ",T=", T, "], got ", v.sizes());
    auto sizes = v.sizes().vec();
    sizes.erase(sizes.begin());
    sizes[0] = B * T;
    flat[k] = v.reshape(sizes);  // [B*T,...]
  }
  return flat;
}

}  // namespace plex::models
