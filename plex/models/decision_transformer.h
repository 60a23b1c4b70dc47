// Decision Transformer baseline (Chen et al. 2021, as in the PLEX reference's
// decision_transformer.py). Config kind "dt"; config.planner is its transformer.
//
// Per step t of a window of T <= K = planner.context steps:
//   s_t = state_encoder(cat(obs feature_t [, proprio_t])) + pe_t
//   a_t = action_encoder(action_t) + pe_t     (missing_action + pe_t when "action" is masked)
//   R_t = return_encoder(rtg_t) + pe_t        (missing_return + pe_t without condition_on_returns)
// tokens (R_0, s_0, a_0, R_1, ...) [B,3T,h] -> embed_ln -> GPT-2 (each m_t repeated 3x)
// -> the output at s_t's token (position 3t+1) -> action_head. pe is the global timestep
// table (episode timesteps < max_timestep), the absolute table (window positions), or
// nothing for relative attention.
//
// Proprio is concatenated to the observation feature only when proprio_dim > 0 and
// "proprio" is not masked. The reference's full-state mode ignores proprio: reproduce it
// with proprio_dim = 0 or "proprio" masked.
//
// Parameter names [reference names, full-state mode]:
//   obs_encoder.*    ObsEncoder (no parameters for lowdim identity)  [none: see ReferenceNames]
//   state_encoder    Linear(F [+ P], h)                             [state_encoder; alias context_encoder]
//   return_encoder   Linear(1, h), only with condition_on_returns   [return_encoder]
//   action_encoder   Linear(a, h), only when actions are not masked [action_encoder]
//   missing_action / missing_return  [h] zero-init placeholders, only when used
//                                                                   [missing_{action,return}_embedding]
//   timestep_table.table  [max_timestep or K, h]; absent for relative  [embed_timestep (global only)]
//   embed_ln                                                        [embed_ln]
//   transformer.*    GPT2 (see gpt2.h)                              [transformer.*]
//   action_head.*    ActionHead (hidden_layers 0: `out` only)       [predict_action.0]
// Layers exist only when the configuration uses them, so parameter counts and optimisers
// see no dead weights; ReferenceNames() lists the reference's counterparts we leave unused.
#pragma once

#include <torch/torch.h>

#include "plex/models/action_head.h"
#include "plex/models/gpt2.h"
#include "plex/models/image_encoder.h"
#include "plex/models/policy.h"
#include "plex/models/position.h"

namespace plex::models {

class DecisionTransformerImpl : public PolicyImpl {
 public:
  // Validates `config`; parameter init draws from the global torch generator.
  explicit DecisionTransformerImpl(const ModelConfig& config);

  // outputs["actions"] [B,T,a] (head mode); losses["action"] (masked mean over steps) and
  // losses["total"] = weights.action * losses["action"]. T <= planner.context.
  PolicyOutput Forward(const Batch& batch, const LossWeights& weights) override;
  // Left-pads (or crops) the window to K steps as the reference evaluator does; [B,a].
  torch::Tensor Act(const Batch& window) override;
  // tune.executor: transformer + action_head (all | last_block | linear_probe | none);
  // tune.embeddings: encoders, placeholders, timestep table, embed_ln (all | none);
  // tune.image_encoder: obs_encoder (all | fc | none). tune.planner is not used.
  void ApplyTune(const TuneConfig& tune) override;
  // Reference DT keys (golden README section 5). Full-state mode (lowdim identity obs, no
  // proprio) maps every layer; otherwise the observation path (obs_encoder,
  // state_encoder) has no reference counterpart and is left out.
  std::vector<ReferenceName> ReferenceNames() const override;

  // Raw action-head output [B,T,P] for a window of T <= K steps.
  torch::Tensor RawActions(const Batch& batch);

  ObsEncoder obs_encoder{nullptr};
  torch::nn::Linear state_encoder{nullptr}, return_encoder{nullptr}, action_encoder{nullptr};
  torch::Tensor missing_action, missing_return;  // [h], undefined when unused
  PositionTable timestep_table{nullptr};         // null for relative
  torch::nn::LayerNorm embed_ln{nullptr};
  GPT2 transformer{nullptr};
  ActionHead action_head{nullptr};

 private:
  bool use_proprio_ = false;
};
TORCH_MODULE(DecisionTransformer);

}  // namespace plex::models
