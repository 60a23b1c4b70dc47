#include "plex/models/bc_rnn.h"

#include "plex/core/error.h"
#include "plex/models/freezing.h"

namespace plex::models {
namespace {
using torch::indexing::Slice;

void CheckShape(const torch::Tensor& t, std::vector<int64_t> want, const char* what) {
  CheckBatchTensor(t, want, std::string("BC-RNN batch: ") + what);
}

// Per-sample cyclic shift along time: out[b,t] = x[b,(t + shift[b]) mod T].
torch::Tensor ShiftTime(const torch::Tensor& x, const torch::Tensor& shift) {
  const int64_t B = x.size(0), T = x.size(1);
  auto idx = (torch::arange(T, shift.options()).unsqueeze(0) + shift.unsqueeze(1)).remainder(T);  // [B,T]
  return x.gather(1, idx.unsqueeze(-1).expand({B, T, x.size(2)}));                                // [B,T,D]
}

// The window with only its last n steps (tensors with a time axis: obs, proprio, mask).
Batch LastSteps(const Batch& w, int64_t T, int64_t n) {
  Batch out;
  for (const auto& [k, v] : w.obs) out.obs[k] = v.index({Slice(), Slice(T - n, T)});
  if (w.proprio.defined()) out.proprio = w.proprio.index({Slice(), Slice(T - n, T)});
  if (w.mask.defined()) out.mask = w.mask.index({Slice(), Slice(T - n, T)});
  return out;
}
}  // namespace

BcRnnImpl::BcRnnImpl(const ModelConfig& config) : PolicyImpl(config) {
  const auto& c = config_;
  c.Validate("BC-RNN config");
  obs_encoder = register_module("obs_encoder", ObsEncoder(c.obs, c.seed));
  use_proprio_ = c.proprio_dim > 0 && !c.IsMasked("proprio");
  const int64_t in = obs_encoder->feature_dim() + (use_proprio_ ? c.proprio_dim : 0);
  rnn = register_module(
      "rnn", torch::nn::LSTM(torch::nn::LSTMOptions(in, c.rnn.hidden).num_layers(c.rnn.layers).batch_first(true)));
  action_head = register_module("action_head", ActionHead(c.action_head, c.rnn.hidden, c.action_dim));
}

torch::Tensor BcRnnImpl::RawActions(const TensorMap& obs, const torch::Tensor& proprio, const torch::Tensor& mask,
                                    int64_t B, int64_t T) {
  auto x = obs_encoder(FoldTime(obs, B, T, "BC-RNN"));  // [B*T,F]: frames are encoded independently
  if (use_proprio_) {
    CheckShape(proprio, {B, T, config_.proprio_dim}, "proprio");
    x = torch::cat({x, proprio.reshape({B * T, -1}).to(x.dtype())}, -1);  // [B*T,F+P]
  }
  x = x.view({B, T, -1});  // [B,T,D]
  torch::Tensor pad;       // [B] left-padding steps per sample
  if (mask.defined()) {
    CheckShape(mask, {B, T}, "mask");
    auto real = (mask > 0.5).to(torch::kLong);  // [B,T] 1 = real step
    const bool left_padded =
        T < 2 || (real.index({Slice(), Slice(1, T)}) >= real.index({Slice(), Slice(0, T - 1)})).all().item<bool>();
    TORCH_CHECK(left_padded, "BC-RNN batch: mask [", B, ",", T,
                "] must be left padding only (0...0 1...1 in every row)");
    pad = T - real.sum(1);  // [B] int64
    x = ShiftTime(x, pad);  // [B,T,D] right-aligned: real steps first
  }
  auto y = std::get<0>(rnn->forward(x));      // [B,T,H] from the zero state
  if (pad.defined()) y = ShiftTime(y, -pad);  // [B,T,H] back to the window's time axis
  return action_head(y);                      // [B,T,P]
}

PolicyOutput BcRnnImpl::Forward(const Batch& b, const LossWeights& w) {
  TORCH_CHECK(b.mask.defined() && b.mask.dim() == 2, "BC-RNN batch: mask must be [B,T], got ",
              b.mask.defined() ? b.mask.sizes() : torch::IntArrayRef{});
  const int64_t B = b.batch_size(), T = b.length();
  auto raw = RawActions(b.obs, b.proprio, b.mask, B, T);  // [B,T,P]
  PolicyOutput out;
  out.outputs["actions"] = action_head->Mode(raw);  // [B,T,a]
  torch::Tensor total = torch::zeros({}, raw.options());
  if (w.action != 0) {
    CheckShape(b.actions, {B, T, config_.action_dim}, "actions (targets)");
    torch::Tensor n;
    auto l = MaskedMean(action_head->Loss(raw, b.actions), b.ActionLossMask(), &n);  // NLL (gmm) or MSE
    out.losses["action"] = l;
    out.loss_counts["action"] = n;
    total = total + w.action * l;
  }
  out.losses["total"] = total;
  return out;
}

torch::Tensor BcRnnImpl::Act(const Batch& window) {
  TORCH_CHECK(!window.obs.empty(), "BC-RNN: Act needs observations");
  const auto& any = window.obs.begin()->second;
  TORCH_CHECK(any.dim() >= 3 && any.size(1) >= 1, "BC-RNN: Act expects obs [B,T>=1,...], got ", any.sizes());
  const int64_t B = any.size(0), T = any.size(1);
  // sliding window: at most `horizon` steps, as in training
  const int64_t n = std::min<int64_t>(T, config_.rnn.horizon);
  Batch w = LastSteps(window, T, n);
  return action_head->Mode(RawActions(w.obs, w.proprio, w.mask, B, n).select(1, n - 1));  // [B,a]
}

void BcRnnImpl::ApplyTune(const TuneConfig& t) {
  const std::string& s = t.executor;
  if (s != "all" && s != "last_block" && s != "linear_probe" && s != "none")
    throw UserError("tune.executor: invalid style '" + s + "' (valid: all | last_block | linear_probe | none)");
  TuneRules rules;
  rules.Encoder(*obs_encoder, "obs_encoder.", t.image_encoder);
  rules.Group("rnn.", s == "all");
  if (s == "last_block") {  // the top LSTM layer: {weight,bias}_{ih,hh}_l<L-1>
    const std::string l = "_l" + std::to_string(config_.rnn.layers - 1);
    for (const char* p : {"rnn.weight_ih", "rnn.weight_hh", "rnn.bias_ih", "rnn.bias_hh"}) rules.Group(p + l, true);
  }
  rules.Group("action_head.", s != "none");
  rules.Apply(*this);
}

}  // namespace plex::models
