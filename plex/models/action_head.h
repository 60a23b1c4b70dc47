// Action heads: map a transformer output token to an action distribution.
//   deterministic  [MLP ->] Linear(h, a) -> tanh, loss = mean_a (a_hat - a)^2
//   gaussian       diagonal Gaussian with tanh-squashed mean, std = softplus + min_std,
//                  loss = -log N(a; mu, std) averaged over action dims
//   gmm            `modes`-component mixture of diagonal Gaussians (robomimic's GMM head:
//                  tanh means, softplus + min_std scales, categorical logits),
//                  loss = -log p(a) / a (per action dim, so weights compare across heads)
// The reference's Gaussian loss has the wrong shape (it broadcasts [B,K,a] against
// [B,K,1]); ours is the per-position NLL above. See docs/reference-deviations.md.
//
// Parameter names: mlp.<2i> hidden Linear layers (ReLU between), `out` the output Linear;
// reference `predict_action.0` = mlp.0, `predict_action.2` = out (PLEX), DT's
// `predict_action.0` = out.
#pragma once

#include <torch/torch.h>

#include "plex/models/config.h"

namespace plex::models {

class ActionHeadImpl : public torch::nn::Module {
 public:
  ActionHeadImpl(const ActionHeadConfig& c, int64_t hidden, int64_t action_dim);

  // x [..., h] -> raw head parameters [..., P]  (P = a, 2a, or modes*(2a+1))
  torch::Tensor forward(const torch::Tensor& x);
  // raw [..., P], target [..., a] -> per-position loss [...]
  torch::Tensor Loss(const torch::Tensor& raw, const torch::Tensor& target) const;
  // raw [..., P] -> the action the policy executes [..., a]: the deterministic output, the
  // Gaussian mean, or the mean of the most likely GMM component
  torch::Tensor Mode(const torch::Tensor& raw) const;
  // raw [..., P] -> a sampled action [..., a] (deterministic head: the output itself)
  torch::Tensor Sample(const torch::Tensor& raw, torch::Generator& gen) const;

  int64_t raw_dim() const;
  const ActionHeadConfig& config() const { return c_; }

  torch::nn::Sequential mlp{nullptr};  // hidden layers (may be empty)
  torch::nn::Linear out{nullptr};

 private:
  ActionHeadConfig c_;
  int64_t a_;
};
TORCH_MODULE(ActionHead);

// Masked mean over (b, t) of a per-position loss [B,T] with mask [B,T] (1 = real).
// `positions`, when given, gets the number of real positions (a detached scalar): what
// PolicyOutput::loss_counts reports.
torch::Tensor MaskedMean(const torch::Tensor& per_position, const torch::Tensor& mask,
                         torch::Tensor* positions = nullptr);

}  // namespace plex::models
