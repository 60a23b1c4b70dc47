#include "plex/models/plex_model.h"

#include "plex/core/phase_timer.h"
#include "plex/models/freezing.h"

namespace plex::models {
namespace {
using torch::indexing::Slice;

void CheckShape(const torch::Tensor& t, std::vector<int64_t> want, const char* what) {
  CheckBatchTensor(t, want, std::string("PLEX batch: ") + what);
}
}  // namespace

PlexModelImpl::PlexModelImpl(const ModelConfig& c) : PolicyImpl(c) {
  const int64_t h = c.hidden;
  obs_encoder = register_module("obs_encoder", ObsEncoder(c.obs, c.seed));
  const int64_t F = obs_encoder->feature_dim();
  image_combiner = register_module("image_combiner", torch::nn::Linear(F, h));
  if (c.proprio_dim > 0) proprio_encoder = register_module("proprio_encoder", torch::nn::Linear(c.proprio_dim, h));
  action_encoder = register_module("action_encoder", torch::nn::Linear(c.action_dim, h));
  if (c.condition_on_returns) return_encoder = register_module("return_encoder", torch::nn::Linear(1, h));
  obs_token = register_module("obs_token", torch::nn::Linear(2 * h, h));
  goal_combiner = register_module("goal_combiner", torch::nn::Linear(F + h, h));
  missing_proprio = register_parameter("missing_proprio", torch::zeros({h}));
  missing_action = register_parameter("missing_action", torch::zeros({h}));
  missing_return = register_parameter("missing_return", torch::zeros({h}));
  planner = register_module("planner", Planner(c.planner, h));
  executor = register_module("executor", Executor(c.executor, c.action_head, h, c.action_dim));
}

torch::Tensor PlexModelImpl::EncodeObservations(const TensorMap& obs, int64_t B, int64_t T) {
  auto features = obs.find(kFeaturesKey);
  ScopedPhase phase("forward.encoder");
  if (features == obs.end()) return obs_encoder(FoldTime(obs, B, T, "PLEX")).view({B, T, -1});  // [B,T,F]
  // cached encoder output (datasets/sampling/embedding_cache.h): only valid while the encoder is frozen,
  // otherwise training would silently stop shaping it
  for (const auto& p : obs_encoder->parameters())
    TORCH_CHECK(!p.requires_grad(), "PLEX batch: obs['", kFeaturesKey,
                "'] (cached embeddings) needs a frozen image encoder (tune.image_encoder: none)");
  TORCH_CHECK(obs.size() == 1, "PLEX batch: obs['", kFeaturesKey, "'] cannot be mixed with other observation keys");
  const auto& f = features->second;
  CheckShape(f, {B, T, obs_encoder->feature_dim()}, "obs['features']");
  return f.to(missing_proprio.dtype());  // [B,T,F]
}

PlexEmbeddings PlexModelImpl::EmbedSteps(const TensorMap& obs, const torch::Tensor& proprio, int64_t B, int64_t T) {
  const auto& c = config_;
  PlexEmbeddings e;
  e.image = image_combiner(EncodeObservations(obs, B, T));  // [B,T,h]
  torch::Tensor prop;
  if (c.IsMasked("proprio") || !proprio_encoder || !proprio.defined()) {
    prop = TileOverTime(missing_proprio, B, T);
  } else {
    CheckShape(proprio, {B, T, c.proprio_dim}, "proprio");
    prop = proprio_encoder(proprio);
  }
  e.integrated = obs_token(torch::cat({e.image, prop}, -1));  // [B,T,h]
  return e;
}

torch::Tensor PlexModelImpl::EmbedActions(const torch::Tensor& actions, int64_t B, int64_t T) {
  if (config_.IsMasked("action") || !actions.defined()) return TileOverTime(missing_action, B, T);
  CheckShape(actions, {B, T, config_.action_dim}, "actions");
  return action_encoder(actions);  // [B,T,h]
}

torch::Tensor PlexModelImpl::EmbedReturns(const torch::Tensor& returns, int64_t B, int64_t T) {
  if (!return_encoder || !returns.defined()) return TileOverTime(missing_return, B, T);
  CheckShape(returns, {B, T, 1}, "returns");
  return return_encoder(returns);  // [B,T,h]
}

torch::Tensor PlexModelImpl::EmbedGoal(const TensorMap& goal, int64_t B, torch::Tensor* goal_image) {
  // the goal goes through the same encoder; it always pairs with the proprio placeholder (a
  // goal image has no proprio) through its own combiner
  TORCH_CHECK(!goal.empty(), "PLEX batch: goal is missing (the planner needs a task specification)");
  const int64_t h = config_.hidden;
  TensorMap g1;
  for (const auto& [k, v] : goal) g1[k] = v.unsqueeze(1);
  auto g = EncodeObservations(g1, B, 1).squeeze(1);                                        // [B,F]
  if (goal_image) *goal_image = image_combiner(g);                                         // [B,h]
  return goal_combiner(torch::cat({g, missing_proprio.view({1, h}).expand({B, h})}, -1));  // [B,h]
}

PlexEmbeddings PlexModelImpl::Embed(const Batch& b, bool with_goal) {
  TORCH_CHECK(b.mask.defined() && b.mask.dim() == 2, "PLEX batch: mask [B,T] is missing");
  const int64_t B = b.batch_size(), T = b.length();
  PlexEmbeddings e = EmbedSteps(b.obs, b.proprio, B, T);
  e.action = EmbedActions(b.actions, B, T);
  e.ret = EmbedReturns(b.returns, B, T);
  if (with_goal) e.goal = EmbedGoal(b.goal, B);
  return e;
}

PolicyOutput PlexModelImpl::Forward(const Batch& b, const LossWeights& w) {
  const auto& c = config_;
  TORCH_CHECK(b.mask.defined() && b.mask.dim() == 2, "PLEX batch: mask [B,T] is missing");
  const int64_t B = b.batch_size(), T = b.length(), L = c.lookahead, K = T - L;
  TORCH_CHECK(K >= 1 && K <= c.planner.context,
              "PLEX training window must have K + L steps with 1 <= K <= ", c.planner.context, " and L = ", L, ", got ",
              T, " steps");
  CheckShape(b.mask, {B, T}, "mask");
  torch::Tensor ts = b.timesteps.defined() ? b.timesteps : torch::zeros({B, T}, b.mask.options().dtype(torch::kLong));
  // EX pretraining (grounded loss only) never runs the planner, so it needs no goal
  PlexEmbeddings e = Embed(b, /*with_goal=*/w.predicted != 0 || w.future != 0);
  auto now = Slice(0, K), ahead = Slice(L, L + K);
  auto mask = b.mask.index({Slice(), now}), steps = ts.index({Slice(), now});  // [B,K]
  auto action_mask = b.ActionLossMask().index({Slice(), now});                 // [B,K]
  auto img = e.image.index({Slice(), now}), ret = e.ret.index({Slice(), now});
  auto target = e.image.index({Slice(), ahead});  // [B,K,h] embedding L steps ahead

  PolicyOutput out;
  out.outputs["target_obs_emb"] = target;
  torch::Tensor total = torch::zeros({}, mask.options());
  auto act_targets = [&] {
    CheckShape(b.actions, {B, T, c.action_dim}, "actions");
    return b.actions.index({Slice(), now});
  };
  auto executor_loss = [&](const torch::Tensor& f, bool pos_on_f, const std::string& path) {
    torch::Tensor n;
    torch::Tensor raw;  // [B,K,P]
    {
      ScopedPhase phase("forward.executor");
      raw = executor(e.integrated.index({Slice(), now}), f, e.action.index({Slice(), now}), mask, steps, pos_on_f);
    }
    ScopedPhase phase("forward.losses");
    out.outputs["actions_" + path + "_path"] = executor->action_head->Mode(raw);
    auto l = MaskedMean(executor->action_head->Loss(raw, act_targets()), action_mask, &n);
    out.loss_counts[path] = n;
    return l;
  };

  if (w.predicted != 0) {
    torch::Tensor pred;  // [B,K,h] pass-through
    {
      ScopedPhase phase("forward.planner");
      pred = planner(e.goal, ret, img, mask, steps);
    }
    out.outputs["pred_obs_emb"] = pred;
    auto l = executor_loss(pred, c.pos_on_predicted, "predicted");
    out.losses["predicted"] = l;
    total = total + w.predicted * l;
  }
  if (w.grounded != 0) {
    auto l = executor_loss(target, /*pos_on_f=*/true, "grounded");
    out.losses["grounded"] = l;
    total = total + w.grounded * l;
  }
  if (w.future != 0) {
    // stop-gradient pass: detached goal and observation embeddings
    torch::Tensor pred_sg;  // [B,K,h]
    {
      ScopedPhase phase("forward.planner");
      pred_sg = planner(e.goal.detach(), ret, img.detach(), mask, steps);
    }
    ScopedPhase phase("forward.losses");
    out.outputs["pred_obs_emb_sg"] = pred_sg;
    out.outputs["current_obs_emb"] = img;  // the copy-the-current-frame baseline of the future loss
    torch::Tensor n;
    auto l = MaskedMean((pred_sg - target.detach()).pow(2).mean(-1), mask, &n);
    out.losses["future"] = l;
    out.loss_counts["future"] = n;
    total = total + w.future * l;
  }
  out.losses["total"] = total;
  return out;
}

torch::Tensor PlexModelImpl::Act(const Batch& window) {
  TORCH_CHECK(window.mask.defined() && window.mask.dim() == 2, "PLEX Act: window mask [B,T] is missing");
  Batch b = PadWindow(window, config_.planner.context);
  torch::Tensor ts = b.timesteps.defined() ? b.timesteps : torch::zeros_like(b.mask, torch::kLong);
  return ActFromEmbeddings(Embed(b), b.mask, ts);
}

torch::Tensor PlexModelImpl::ActFromEmbeddings(const PlexEmbeddings& e, const torch::Tensor& mask,
                                               const torch::Tensor& ts, const torch::Tensor& ex_only_target) {
  const auto& c = config_;
  const int64_t B = e.image.size(0), K = e.image.size(1);
  torch::Tensor f;
  bool pos_on_f = c.pos_on_predicted;
  if (ex_only_target.defined()) {
    CheckShape(ex_only_target, {B, c.hidden}, "EX-only target");
    f = ex_only_target.unsqueeze(1).expand({B, K, c.hidden});  // [B,K,h]
    pos_on_f = true;
  } else {
    ScopedPhase phase("forward.planner");
    f = planner(e.goal, e.ret, e.image, mask, ts);  // [B,K,h]
  }
  ScopedPhase phase("forward.executor");
  auto raw = executor(e.integrated, f, e.action, mask, ts, pos_on_f, /*last_step_only=*/true);  // [B,1,P]
  return executor->action_head->Mode(raw.select(1, 0)).view({B, c.action_dim});
}

void PlexModelImpl::ApplyTune(const TuneConfig& t) {
  TuneRules rules;
  rules.Encoder(*obs_encoder, "obs_encoder.", t.image_encoder);
  for (const char* p : {"image_combiner.", "proprio_encoder.", "action_encoder.", "return_encoder.", "obs_token.",
                        "goal_combiner.", "missing_proprio", "missing_action", "missing_return"})
    rules.Group(p, t.embeddings == "all");
  rules.Transformer("planner.", "planner.gpt.", config_.planner.layers, {"planner.input_ln.", "planner.positions."}, {},
                    t.planner);
  rules.Transformer("executor.", "executor.gpt.", config_.executor.layers, {"executor.positions."},
                    {"executor.action_head."}, t.executor);
  if (t.reference_always_trainable)
    for (const char* p : {"executor.action_head.", "missing_proprio", "missing_action", "missing_return"})
      rules.Group(p, true);
  rules.Apply(*this);
}

std::vector<ReferenceName> PlexModelImpl::ReferenceNames() const {
  std::vector<ReferenceName> n;
  auto lin = [&](const torch::nn::Linear& l, const std::string& ours, const std::string& ref) {
    if (!l) return;
    n.push_back({ours + ".weight", ref + ".weight"});
    n.push_back({ours + ".bias", ref + ".bias"});
  };
  AppendObsEncoderNames(*obs_encoder, "obs_encoder.", "image_encoder.", &n);
  lin(image_combiner, "image_combiner", "image_obs_combiner");
  lin(proprio_encoder, "proprio_encoder", "proprio_encoder");
  lin(action_encoder, "action_encoder", "action_encoder");
  lin(return_encoder, "return_encoder", "return_encoder");
  lin(obs_token, "obs_token", "image_and_proprio_emb_combiner");
  lin(goal_combiner, "goal_combiner", "obs_combiner");
  n.push_back({"missing_proprio", "missing_proprio_embedding"});
  n.push_back({"missing_action", "missing_action_embedding"});
  n.push_back({"missing_return", "missing_return_embedding"});
  n.push_back({"planner.input_ln.weight", "embed_obs_tr_ln.weight"});
  n.push_back({"planner.input_ln.bias", "embed_obs_tr_ln.bias"});
  AppendGPT2Names(*planner->gpt, "planner.gpt.", "obs_transformer.", &n);
  AppendGPT2Names(*executor->gpt, "executor.gpt.", "inv_d_transformer.", &n);
  if (planner->positions->table) n.push_back({"planner.positions.table.weight", "embed_obs_tr_timestep.weight"});
  if (executor->positions->table) n.push_back({"executor.positions.table.weight", "embed_inv_d_tr_timestep.weight"});
  const auto& head = *executor->action_head;  // reference: Sequential(Linear, ReLU, ..., Linear, Tanh)
  for (size_t i = 0; i < head.mlp->size(); i += 2)
    lin(torch::nn::Linear(head.mlp->ptr<torch::nn::LinearImpl>(i)), "executor.action_head.mlp." + std::to_string(i),
        "predict_action." + std::to_string(i));
  lin(head.out, "executor.action_head.out", "predict_action." + std::to_string(head.mlp->size()));
  if (!return_encoder) {  // the reference always creates it; unused in BC mode
    n.push_back({"", "return_encoder.weight"});
    n.push_back({"", "return_encoder.bias"});
  }
  if (!proprio_encoder) {
    n.push_back({"", "proprio_encoder.weight"});
    n.push_back({"", "proprio_encoder.bias"});
  }
  return n;
}

}  // namespace plex::models

namespace plex::models {

std::vector<ComponentSpec> PlexModelImpl::Components() const {
  const auto& c = config_;
  const int64_t h = c.hidden, p = c.proprio_dim;
  std::vector<ComponentSpec> rows;
  if (obs_encoder->cameras) {
    for (const auto& cam : c.obs.image.cameras) {
      const std::string base = "obs_encoder.cameras." + cam;
      rows.push_back({base + ".trunk", "image_encoder." + cam + " conv trunk", 0, ""});
      rows.push_back({base + ".pool", "image_encoder." + cam + " spatial softmax", 0, ""});
      rows.push_back({base + ".fc", "image_encoder." + cam + " Linear", 0, ""});
    }
  }
  rows.push_back({"obs_encoder", "image_encoder", 0, ""});  // low-dim MLP, if any
  const std::string wte = "its GPT-2 token table wte (" + std::to_string(h) + ") is never used";
  rows.push_back({"planner.gpt", "obs_transformer", h, wte});
  rows.push_back({"executor.gpt", "inv_d_transformer", h, wte});
  rows.push_back({"planner.input_ln", "embed_obs_tr_ln", 0, ""});
  rows.push_back({"obs_token", "image_and_proprio_emb_combiner", 0, ""});
  rows.push_back({"goal_combiner", "obs_combiner", 0, ""});
  rows.push_back({"executor.action_head", "predict_action", 0, ""});
  rows.push_back({"image_combiner", "image_obs_combiner", 0, ""});
  rows.push_back({"planner.positions", "embed_obs_tr_timestep", 0, ""});
  rows.push_back({"executor.positions", "embed_inv_d_tr_timestep", 0, ""});
  rows.push_back({"proprio_encoder", "proprio_encoder", proprio_encoder ? 0 : (p > 0 ? p * h + h : 0), ""});
  rows.push_back({"action_encoder", "action_encoder", 0, ""});
  rows.push_back({"return_encoder", "return_encoder", return_encoder ? 0 : 2 * h,
                  return_encoder ? "" : "BC mode: returns are a placeholder, the encoder is unused"});
  rows.push_back({"missing_proprio", "missing_proprio_embedding", 0, ""});
  rows.push_back({"missing_action", "missing_action_embedding", 0, ""});
  rows.push_back({"missing_return", "missing_return_embedding", 0, ""});
  rows.push_back({"", "missing_{context,state,image}_embedding", 3 * h, "never used by the reference"});
  rows.push_back({"", "predict_proprio", p > 0 ? h * p + p : h + 1, "head the reference never trains"});
  rows.push_back({"", "predict_return", h + 1, "head the reference never trains"});
  rows.push_back({"", "embed_inv_d_ln", 2 * h, "executor input LayerNorm the reference never applies"});
  return rows;
}

}  // namespace plex::models
