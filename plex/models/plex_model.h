// The PLEX planner-executor model (Thomas et al., CoRL 2023, section 3).
//
//   obs_encoder     per-camera image encoders (or the low-dim encoder)   [image_encoder]
//   image_combiner  Linear(F, h): per-step image embedding e_img         [image_obs_combiner]
//   proprio_encoder Linear(p, h)                                         [proprio_encoder]
//   action_encoder  Linear(a, h)                                         [action_encoder]
//   return_encoder  Linear(1, h), only with condition_on_returns         [return_encoder]
//   obs_token       Linear(2h, h) over cat(e_img, e_prop): executor o_t  [image_and_proprio_emb_combiner]
//   goal_combiner   Linear(F + h, h) over cat(goal feature, missing_proprio)  [obs_combiner]
//   missing_{proprio,action,return}  trainable placeholders [h], zero init  [missing_*_embedding]
//   planner, executor (see planner.h / executor.h)
//
// Training forward on a window of T = K + L steps:
//   planner pass-through on (goal, e_ret, e_img[:K]) -> pred, feeds the predicted path
//   planner stop-gradient pass on detached goal and e_img[:K] -> pred_sg, for the future
//     loss only: the planner loss never reaches the encoders (paper eq. 1)
//   executor grounded path: f = e_img[L:L+K] (true future embedding)
//   executor predicted path: f = pred
//   losses: grounded / predicted action losses, future = masked mean_h (pred_sg - sg(e_img[L:]))^2
#pragma once

#include <torch/torch.h>

#include "plex/models/executor.h"
#include "plex/models/image_encoder.h"
#include "plex/models/planner.h"
#include "plex/models/policy.h"

namespace plex::models {

// Per-step embeddings of a window (what the transformers consume; also what an embedding
// cache stores).
struct PlexEmbeddings {
  torch::Tensor image;       // [B,T,h] e_img
  torch::Tensor integrated;  // [B,T,h] executor observation tokens
  torch::Tensor action;      // [B,T,h]
  torch::Tensor ret;         // [B,T,h]
  torch::Tensor goal;        // [B,h]
};

class PlexModelImpl : public PolicyImpl {
 public:
  explicit PlexModelImpl(const ModelConfig& config);

  PolicyOutput Forward(const Batch& batch, const LossWeights& weights) override;
  torch::Tensor Act(const Batch& window) override;
  void ApplyTune(const TuneConfig& tune) override;
  std::vector<ReferenceName> ReferenceNames() const override;
  std::vector<ComponentSpec> Components() const override;

  // Encodes a batch (all T steps) into token embeddings; the goal token only when asked.
  PlexEmbeddings Embed(const Batch& batch, bool with_goal = true);
  // Per-step image features before image_combiner: obs [B,T,...] -> [B,T,F].
  torch::Tensor EncodeObservations(const TensorMap& obs, int64_t B, int64_t T);

  // The pieces of Embed, for callers that keep per-step embeddings (plex/deploy/controller.h
  // encodes each new frame once and reuses the history's embeddings):
  // obs [B,T,...] and proprio [B,T,P] (or undefined) -> e.image and e.integrated [B,T,h];
  // the other fields stay undefined.
  PlexEmbeddings EmbedSteps(const TensorMap& obs, const torch::Tensor& proprio, int64_t B, int64_t T);
  // Action tokens [B,T,h]: action_encoder(actions [B,T,A]), or the placeholder when actions
  // are masked or undefined.
  torch::Tensor EmbedActions(const torch::Tensor& actions, int64_t B, int64_t T);
  // Return tokens [B,T,h]: return_encoder(returns [B,T,1]) with condition_on_returns and
  // defined returns, else the placeholder.
  torch::Tensor EmbedReturns(const torch::Tensor& returns, int64_t B, int64_t T);
  // Goal token [B,h] from goal [B,...] (camera images or "state"); when `goal_image` is
  // given it also receives the goal's image embedding image_combiner(encode(goal)) [B,h]
  // (the EX-only target).
  torch::Tensor EmbedGoal(const TensorMap& goal, int64_t B, torch::Tensor* goal_image = nullptr);
  // Act on precomputed embeddings of a K-step window (e.image, e.integrated, e.action, e.ret
  // [B,K,h], e.goal [B,h]) with mask [B,K] and timesteps [B,K]: planner then executor, the
  // last step's action [B,a]. With `ex_only_target` [B,h] defined the planner is skipped and
  // that embedding is the executor's target at every step (EX-only; it gets the absolute /
  // global table like the grounded path's targets), and e.goal is not read.
  // Act(window) == ActFromEmbeddings(Embed(PadWindow(window, K)), ...).
  torch::Tensor ActFromEmbeddings(const PlexEmbeddings& e, const torch::Tensor& mask, const torch::Tensor& timesteps,
                                  const torch::Tensor& ex_only_target = {});

  ObsEncoder obs_encoder{nullptr};
  torch::nn::Linear image_combiner{nullptr}, proprio_encoder{nullptr}, action_encoder{nullptr}, return_encoder{nullptr},
      obs_token{nullptr}, goal_combiner{nullptr};
  torch::Tensor missing_proprio, missing_action, missing_return;
  Planner planner{nullptr};
  Executor executor{nullptr};
};

}  // namespace plex::models
