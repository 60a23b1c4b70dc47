// PLEX planner ("observation transformer"): given the goal token and the window's image
// embeddings, predicts the embedding of the frame `lookahead` steps ahead at each step.
// Tokens: [goal, R_0, o_0, R_1, o_1, ...] (1 + 2K), input LayerNorm, GPT-2; the prediction
// for step t is the output at o_t's token (position 2 + 2t).
//
// Names: input_ln [embed_obs_tr_ln], gpt.* [obs_transformer.*],
//        positions.table [embed_obs_tr_timestep] (absolute / global only).
#pragma once

#include <torch/torch.h>

#include "plex/models/config.h"
#include "plex/models/gpt2.h"
#include "plex/models/position.h"

namespace plex::models {

class PlannerImpl : public torch::nn::Module {
 public:
  PlannerImpl(const TransformerConfig& c, int64_t hidden);

  // goal [B,h], returns [B,K,h] (return tokens: embeddings or placeholders), images [B,K,h],
  // mask [B,K], timesteps [B,K] -> predicted future image embeddings [B,K,h].
  // The absolute/global table is added to image and return tokens, not to the goal token.
  torch::Tensor forward(const torch::Tensor& goal, const torch::Tensor& returns, const torch::Tensor& images,
                        const torch::Tensor& mask, const torch::Tensor& timesteps);

  torch::nn::LayerNorm input_ln{nullptr};
  GPT2 gpt{nullptr};
  PositionTable positions{nullptr};
};
TORCH_MODULE(Planner);

// GPT2 options from a transformer config (shared by planner, executor and DT).
GPT2Options MakeGPT2Options(const TransformerConfig& c, int64_t hidden);

}  // namespace plex::models
