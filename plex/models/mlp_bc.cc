#include "plex/models/mlp_bc.h"

#include "plex/core/error.h"
#include "plex/models/freezing.h"

namespace plex::models {
namespace {
using torch::indexing::Slice;

void CheckShape(const torch::Tensor& t, std::vector<int64_t> want, const char* what) {
  CheckBatchTensor(t, want, std::string("MLP-BC batch: ") + what);
}
}  // namespace

MlpBcImpl::MlpBcImpl(const ModelConfig& config) : PolicyImpl(config) {
  const auto& c = config_;
  c.Validate("MLP-BC config");
  if (c.mlp_hidden.empty()) throw UserError("MLP-BC config: key 'mlp_hidden': needs at least one layer");
  obs_encoder = register_module("obs_encoder", ObsEncoder(c.obs, c.seed));
  use_proprio_ = c.proprio_dim > 0 && !c.IsMasked("proprio");
  int64_t in = obs_encoder->feature_dim() + (use_proprio_ ? c.proprio_dim : 0);
  mlp = register_module("mlp", torch::nn::Sequential());
  for (int w : c.mlp_hidden) {
    TORCH_CHECK(w >= 1, "MLP-BC config: mlp_hidden sizes must be >= 1, got ", w);
    mlp->push_back(torch::nn::Linear(in, w));
    mlp->push_back(torch::nn::ReLU());
    in = w;
  }
  action_head = register_module("action_head", ActionHead(c.action_head, in, c.action_dim));
}

torch::Tensor MlpBcImpl::RawActions(const TensorMap& obs, const torch::Tensor& proprio, int64_t B, int64_t T) {
  auto x = obs_encoder(FoldTime(obs, B, T, "MLP-BC"));  // [B*T,F]: every step is independent
  if (use_proprio_) {
    CheckShape(proprio, {B, T, config_.proprio_dim}, "proprio");
    x = torch::cat({x, proprio.reshape({B * T, -1}).to(x.dtype())}, -1);  // [B*T,F+P]
  }
  auto raw = action_head(mlp->forward(x));  // [B*T,P]
  return raw.view({B, T, -1});              // [B,T,P]
}

PolicyOutput MlpBcImpl::Forward(const Batch& b, const LossWeights& w) {
  TORCH_CHECK(b.mask.defined() && b.mask.dim() == 2, "MLP-BC batch: mask must be [B,T], got ",
              b.mask.defined() ? b.mask.sizes() : torch::IntArrayRef{});
  const int64_t B = b.batch_size(), T = b.length();
  auto raw = RawActions(b.obs, b.proprio, B, T);  // [B,T,P]
  PolicyOutput out;
  out.outputs["actions"] = action_head->Mode(raw);  // [B,T,a]
  torch::Tensor total = torch::zeros({}, raw.options());
  if (w.action != 0) {
    CheckShape(b.actions, {B, T, config_.action_dim}, "actions (targets)");
    torch::Tensor n;
    auto l = MaskedMean(action_head->Loss(raw, b.actions), b.ActionLossMask(), &n);
    out.losses["action"] = l;
    out.loss_counts["action"] = n;
    total = total + w.action * l;
  }
  out.losses["total"] = total;
  return out;
}

torch::Tensor MlpBcImpl::Act(const Batch& window) {
  TORCH_CHECK(!window.obs.empty(), "MLP-BC: Act needs observations");
  const auto& any = window.obs.begin()->second;
  TORCH_CHECK(any.dim() >= 3 && any.size(1) >= 1, "MLP-BC: Act expects obs [B,T>=1,...], got ", any.sizes());
  const int64_t B = any.size(0), T = any.size(1);
  TensorMap last;  // only the newest step matters
  for (const auto& [k, v] : window.obs) last[k] = v.index({Slice(), Slice(T - 1, T)});
  torch::Tensor prop;
  if (use_proprio_ && window.proprio.defined()) prop = window.proprio.index({Slice(), Slice(T - 1, T)});
  return action_head->Mode(RawActions(last, prop, B, 1).select(1, 0));  // [B,a]
}

void MlpBcImpl::ApplyTune(const TuneConfig& t) {
  const std::string& s = t.executor;
  if (s != "all" && s != "last_block" && s != "linear_probe" && s != "none")
    throw UserError("tune.executor: invalid style '" + s + "' (valid: all | last_block | linear_probe | none)");
  TuneRules rules;
  rules.Encoder(*obs_encoder, "obs_encoder.", t.image_encoder);
  rules.Group("mlp.", s == "all");
  if (s == "last_block") rules.Group("mlp." + std::to_string(mlp->size() - 2) + ".", true);  // last Linear
  rules.Group("action_head.", s != "none");
  rules.Apply(*this);
}

}  // namespace plex::models
