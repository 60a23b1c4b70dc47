// Robomimic's BC-RNN baseline (config kind "bc_rnn"; Mandlekar et al. 2021): per-step
// features -> multi-layer LSTM from a zero state -> action head at every step.
//
//   obs_encoder.*  ObsEncoder: per camera crop -> ResNet-18 / light trunk -> spatial softmax
//                  -> Linear(2*keypoints, 64), the encoder PLEX reuses (or lowdim identity /
//                  MLP); camera features in obs.image.cameras order
//   rnn.*          torch::nn::LSTM(F [+ P], rnn.hidden, rnn.layers), batch first; PyTorch's
//                  names (rnn.weight_ih_l0, rnn.weight_hh_l0, rnn.bias_ih_l0, ...)
//   action_head.*  ActionHead over rnn.hidden (Robomimic: gmm, 5 modes, tanh means,
//                  softplus + 1e-4 scales, no hidden layers)
//
// Proprio (raw, no encoder) joins the features when proprio_dim > 0 and "proprio" is not
// masked, as Robomimic concatenates its low-dim keys with the camera features.
//
// Windows are left padded (mask 0). Padding must not reach the LSTM state, so each sample
// is right-aligned before the LSTM (its real steps first, from the zero state) and shifted
// back after it: a real step's output depends only on that sample's real steps up to it.
//
// Deployment (Act) is a sliding window: the LSTM runs from a zero state over the given
// window's real steps (the last rnn.horizon = planner.context of them) and the last step's
// action is returned, so every action sees the same up-to-horizon history the model trained
// on. Robomimic instead carries the LSTM state step by step and resets it every `horizon`
// steps, so its action at step t sees only the last (t mod horizon) + 1 steps. GMM heads
// execute the mean of the most likely mode (Robomimic's low-noise eval samples the mode).
// See docs/reference-deviations.md, "Baselines". No reference checkpoints:
// ReferenceNames() is empty.
#pragma once

#include <torch/torch.h>

#include "plex/models/action_head.h"
#include "plex/models/image_encoder.h"
#include "plex/models/policy.h"

namespace plex::models {

class BcRnnImpl : public PolicyImpl {
 public:
  // Validates `config`; parameter init draws from the global torch generator.
  explicit BcRnnImpl(const ModelConfig& config);

  // outputs["actions"] [B,T,a] (every step); losses["action"] = masked mean over real steps
  // of samples with real actions, losses["total"] = weights.action * losses["action"].
  PolicyOutput Forward(const Batch& batch, const LossWeights& weights) override;
  // The LSTM over the window's last rnn.horizon steps from a zero state; the last step's
  // action [B,a].
  torch::Tensor Act(const Batch& window) override;
  // tune.executor: rnn + action_head (all | last_block = last LSTM layer + head |
  // linear_probe = head | none); tune.image_encoder: obs_encoder (all | fc | none).
  // tune.planner and tune.embeddings govern nothing here.
  void ApplyTune(const TuneConfig& tune) override;
  // Empty: Robomimic is a baseline, not the PLEX reference.
  std::vector<ReferenceName> ReferenceNames() const override { return {}; }

  // Raw action-head output [B,T,P] for obs [B,T,...], proprio [B,T,P] (if used) and a
  // left-padding mask [B,T] (undefined = every step real).
  torch::Tensor RawActions(const TensorMap& obs, const torch::Tensor& proprio, const torch::Tensor& mask, int64_t B,
                           int64_t T);

  ObsEncoder obs_encoder{nullptr};
  torch::nn::LSTM rnn{nullptr};
  ActionHead action_head{nullptr};

 private:
  bool use_proprio_ = false;
};
TORCH_MODULE(BcRnn);

}  // namespace plex::models
