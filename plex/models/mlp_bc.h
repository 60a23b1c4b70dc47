// MLP behaviour cloning baseline (config kind "mlp_bc"): a per-step policy
// a_t = head(MLP(cat(obs feature_t [, proprio_t]))), no history, no returns, no goal.
//
//   obs_encoder.*  ObsEncoder (image cameras, or lowdim identity / MLP; identity has no
//                  parameters)
//   mlp.*          Linear + ReLU per config.mlp_hidden entry (Linears at mlp.0, mlp.2, ...)
//   action_head.*  ActionHead over the MLP's output width (mlp_hidden.back()); its own
//                  hidden_layers add Linear(w, w) + ReLU layers on top of the MLP
//
// Proprio (raw, no encoder) joins the feature when proprio_dim > 0 and "proprio" is not
// masked. The reference's MLP-BC flattens the whole window (goal + obs + action
// embeddings) into one vector and predicts only the last action; this one is per step, so
// it trains on every real step of a window and deploys on the last one.
// No reference counterpart for checkpoints: ReferenceNames() is empty.
#pragma once

#include <torch/torch.h>

#include "plex/models/action_head.h"
#include "plex/models/image_encoder.h"
#include "plex/models/policy.h"

namespace plex::models {

class MlpBcImpl : public PolicyImpl {
 public:
  // Validates `config`; parameter init draws from the global torch generator.
  explicit MlpBcImpl(const ModelConfig& config);

  // outputs["actions"] [B,T,a]; losses["action"] = masked mean over steps,
  // losses["total"] = weights.action * losses["action"].
  PolicyOutput Forward(const Batch& batch, const LossWeights& weights) override;
  // Only the window's last step is used: [B,a].
  torch::Tensor Act(const Batch& window) override;
  // tune.executor: mlp + action_head (all | last_block = last mlp Linear + head |
  // linear_probe = head | none); tune.image_encoder: obs_encoder (all | fc | none).
  // tune.planner and tune.embeddings govern nothing here.
  void ApplyTune(const TuneConfig& tune) override;
  // Empty: the reference MLP-BC has a different layout (see above).
  std::vector<ReferenceName> ReferenceNames() const override { return {}; }

  // Raw action-head output [B,T,P] for obs [B,T,...] and proprio [B,T,P] (if used).
  torch::Tensor RawActions(const TensorMap& obs, const torch::Tensor& proprio, int64_t B, int64_t T);

  ObsEncoder obs_encoder{nullptr};
  torch::nn::Sequential mlp{nullptr};
  ActionHead action_head{nullptr};

 private:
  bool use_proprio_ = false;
};
TORCH_MODULE(MlpBc);

}  // namespace plex::models
