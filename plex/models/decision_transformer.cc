#include "plex/models/decision_transformer.h"

#include "plex/core/error.h"
#include "plex/models/freezing.h"
#include "plex/models/planner.h"

namespace plex::models {
namespace {

void CheckShape(const torch::Tensor& t, std::vector<int64_t> want, const char* what) {
  CheckBatchTensor(t, want, std::string("Decision Transformer batch: ") + what);
}

}  // namespace

DecisionTransformerImpl::DecisionTransformerImpl(const ModelConfig& config) : PolicyImpl(config) {
  const auto& c = config_;
  c.Validate("Decision Transformer config");
  const int64_t h = c.hidden;
  obs_encoder = register_module("obs_encoder", ObsEncoder(c.obs, c.seed));
  use_proprio_ = c.proprio_dim > 0 && !c.IsMasked("proprio");
  const int64_t in = obs_encoder->feature_dim() + (use_proprio_ ? c.proprio_dim : 0);
  state_encoder = register_module("state_encoder", torch::nn::Linear(in, h));
  if (c.condition_on_returns)
    return_encoder = register_module("return_encoder", torch::nn::Linear(1, h));
  else
    missing_return = register_parameter("missing_return", torch::zeros({h}));  // BC mode
  if (c.IsMasked("action"))
    missing_action = register_parameter("missing_action", torch::zeros({h}));
  else
    action_encoder = register_module("action_encoder", torch::nn::Linear(c.action_dim, h));
  const PositionKind pk = ParsePositionKind(c.planner.position);
  if (pk != PositionKind::kRelative)
    timestep_table = register_module("timestep_table", PositionTable(pk, c.planner.context, c.planner.max_timestep, h));
  embed_ln = register_module("embed_ln", torch::nn::LayerNorm(torch::nn::LayerNormOptions({h}).eps(1e-5)));
  transformer = register_module("transformer", GPT2(MakeGPT2Options(c.planner, h)));
  action_head = register_module("action_head", ActionHead(c.action_head, h, c.action_dim));
}

torch::Tensor DecisionTransformerImpl::RawActions(const Batch& b) {
  const auto& c = config_;
  TORCH_CHECK(b.mask.defined() && b.mask.dim() == 2, "Decision Transformer batch: mask must be [B,T], got ",
              b.mask.defined() ? b.mask.sizes() : torch::IntArrayRef{});
  const int64_t B = b.batch_size(), T = b.length(), h = c.hidden;
  TORCH_CHECK(T >= 1 && T <= c.planner.context, "Decision Transformer: window of ", T, " steps, expected 1..",
              c.planner.context, " (planner.context)");

  // state tokens
  auto feat = obs_encoder(FoldTime(b.obs, B, T, "Decision Transformer")).view({B, T, -1});  // [B,T,F]
  if (use_proprio_) {
    CheckShape(b.proprio, {B, T, c.proprio_dim}, "proprio");
    feat = torch::cat({feat, b.proprio.to(feat.dtype())}, -1);  // [B,T,F+P]
  }
  auto s = state_encoder(feat);  // [B,T,h]

  // action and return tokens (placeholders when masked / in BC mode)
  torch::Tensor a, r;
  if (action_encoder) {
    CheckShape(b.actions, {B, T, c.action_dim}, "actions");
    a = action_encoder(b.actions);  // [B,T,h]
  } else {
    a = TileOverTime(missing_action, B, T);  // [B,T,h]
  }
  if (return_encoder) {
    CheckShape(b.returns, {B, T, 1}, "returns (return-to-go)");
    r = return_encoder(b.returns);  // [B,T,h]
  } else {
    r = TileOverTime(missing_return, B, T);  // [B,T,h]
  }

  // one position vector per step, shared by its three tokens (placeholders included, as
  // in the reference)
  if (timestep_table) {
    torch::Tensor ts = b.timesteps;
    if (timestep_table->kind() == PositionKind::kGlobal)
      CheckShape(ts, {B, T}, "timesteps (global position encoding)");
    else if (!ts.defined())
      ts = torch::zeros({B, T}, b.mask.options().dtype(torch::kLong));  // absolute: values unused
    auto pe = timestep_table(ts);                                       // [B,T,h]
    s = s + pe;
    a = a + pe;
    r = r + pe;
  }

  auto tokens = embed_ln(torch::stack({r, s, a}, 2).reshape({B, 3 * T, h}));    // [B,3T,h] (R,s,a)*T
  auto token_mask = b.mask.unsqueeze(2).expand({B, T, 3}).reshape({B, 3 * T});  // [B,3T]
  auto x = transformer(tokens, token_mask).view({B, T, 3, h}).select(2, 1);     // [B,T,h] at s_t
  return action_head(x);                                                        // [B,T,P]
}

PolicyOutput DecisionTransformerImpl::Forward(const Batch& b, const LossWeights& w) {
  auto raw = RawActions(b);  // [B,T,P]
  PolicyOutput out;
  out.outputs["actions"] = action_head->Mode(raw);  // [B,T,a]
  torch::Tensor total = torch::zeros({}, raw.options());
  if (w.action != 0) {
    CheckShape(b.actions, {b.batch_size(), b.length(), config_.action_dim}, "actions (targets)");
    torch::Tensor n;
    auto l = MaskedMean(action_head->Loss(raw, b.actions), b.ActionLossMask(), &n);
    out.losses["action"] = l;
    out.loss_counts["action"] = n;
    total = total + w.action * l;
  }
  out.losses["total"] = total;
  return out;
}

torch::Tensor DecisionTransformerImpl::Act(const Batch& window) {
  Batch w = window;
  TORCH_CHECK(!w.obs.empty(), "Decision Transformer: Act needs observations");
  if (!w.mask.defined()) {  // an unpadded window: every step is real
    const auto& any = w.obs.begin()->second;
    w.mask = torch::ones({any.size(0), any.size(1)}, any.options().dtype(torch::kFloat));
  }
  Batch b = PadWindow(w, config_.planner.context);
  auto raw = RawActions(b);                                  // [B,K,P]
  return action_head->Mode(raw.select(1, raw.size(1) - 1));  // [B,a]
}

void DecisionTransformerImpl::ApplyTune(const TuneConfig& t) {
  if (t.embeddings != "all" && t.embeddings != "none")
    throw UserError("tune.embeddings: invalid style '" + t.embeddings + "' (valid: all | none)");
  TuneRules rules;
  rules.Encoder(*obs_encoder, "obs_encoder.", t.image_encoder);
  for (const char* p : {"state_encoder.", "return_encoder.", "action_encoder.", "missing_action", "missing_return",
                        "timestep_table.", "embed_ln."})
    rules.Group(p, t.embeddings == "all");
  rules.Transformer("transformer.", "transformer.", config_.planner.layers, {}, {"action_head."}, t.executor);
  if (t.reference_always_trainable)  // the same trajectory-model rule as PLEX's (config.h)
    for (const char* p : {"action_head.", "missing_action", "missing_return"}) rules.Group(p, true);
  rules.Apply(*this);
}

std::vector<ReferenceName> DecisionTransformerImpl::ReferenceNames() const {
  const auto& c = config_;
  std::vector<ReferenceName> n;
  auto lin = [&](const std::string& ours, const std::string& ref) {
    n.push_back({ours + ".weight", ref + ".weight"});
    n.push_back({ours + ".bias", ref + ".bias"});
  };
  // keys the reference always creates that this configuration does not use
  auto unused = [&](const std::string& ref) { n.push_back({"", ref}); };

  const bool full_state = c.obs.kind == "lowdim" && c.obs.lowdim_encoder == "identity" && !use_proprio_;
  if (full_state) lin("state_encoder", "state_encoder");
  unused("missing_proprio_embedding");  // full-state mode passes no proprio
  if (return_encoder) {
    lin("return_encoder", "return_encoder");
    unused("missing_return_embedding");
  } else {
    n.push_back({"missing_return", "missing_return_embedding"});
    unused("return_encoder.weight");
    unused("return_encoder.bias");
  }
  if (action_encoder) {
    lin("action_encoder", "action_encoder");
    unused("missing_action_embedding");
  } else {
    n.push_back({"missing_action", "missing_action_embedding"});
    unused("action_encoder.weight");
    unused("action_encoder.bias");
  }
  // the reference has only the global table (or none with relative attention)
  if (timestep_table && timestep_table->kind() == PositionKind::kGlobal)
    n.push_back({"timestep_table.table.weight", "embed_timestep.weight"});
  n.push_back({"embed_ln.weight", "embed_ln.weight"});
  n.push_back({"embed_ln.bias", "embed_ln.bias"});
  AppendGPT2Names(*transformer, "transformer.", "transformer.", &n);
  // reference head: Sequential(Linear, ReLU, ..., Linear, Tanh); the DT uses one Linear.
  // Only the deterministic head has this layout.
  if (c.action_head.kind == "deterministic") {
    const auto& head = *action_head;
    for (size_t i = 0; i < head.mlp->size(); i += 2)
      lin("action_head.mlp." + std::to_string(i), "predict_action." + std::to_string(i));
    lin("action_head.out", "predict_action." + std::to_string(head.mlp->size()));
  }
  return n;
}

}  // namespace plex::models
