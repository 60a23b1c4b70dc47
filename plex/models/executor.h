// PLEX executor ("inverse-dynamics transformer"): from the observation history and a target
// embedding of the next frame, infers the current action. Tokens per step
// [o_t, f_t, a_t] (3K), no input LayerNorm (as the reference), GPT-2; the action is read
// from the f_t token's output (position 3t + 1). Windows longer than the executor's
// context are folded into chunks of `context` steps.
//
// Names: gpt.* [inv_d_transformer.*], positions.table [embed_inv_d_tr_timestep],
//        action_head.* [predict_action.*].
#pragma once

#include <torch/torch.h>

#include "plex/models/action_head.h"
#include "plex/models/config.h"
#include "plex/models/gpt2.h"
#include "plex/models/position.h"

namespace plex::models {

class ExecutorImpl : public torch::nn::Module {
 public:
  ExecutorImpl(const TransformerConfig& c, const ActionHeadConfig& head, int64_t hidden, int64_t action_dim);

  // obs [B,T,h], targets [B,T,h], actions [B,T,h] (embeddings or placeholders), mask [B,T],
  // timesteps [B,T] -> raw action-head output [B,T,P]. `pos_on_targets` adds the
  // absolute/global table to the target tokens too. `last_step_only` (deployment): the last
  // step's output alone, [B,1,P], through only its token in the last block, when the window
  // is one executor context long (otherwise every step is computed and the last one kept).
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& targets, const torch::Tensor& actions,
                        const torch::Tensor& mask, const torch::Tensor& timesteps, bool pos_on_targets,
                        bool last_step_only = false);

  GPT2 gpt{nullptr};
  PositionTable positions{nullptr};
  ActionHead action_head{nullptr};

 private:
  int64_t context_;
};
TORCH_MODULE(Executor);

}  // namespace plex::models
