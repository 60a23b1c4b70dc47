#include "plex/models/planner.h"

namespace plex::models {

GPT2Options MakeGPT2Options(const TransformerConfig& c, int64_t hidden) {
  return GPT2Options(hidden, c.layers, c.heads)
      .relative(c.position == "relative")
      .resid_dropout(c.resid_dropout)
      .attn_dropout(c.attn_dropout)
      .embd_dropout(c.embd_dropout);
}

PlannerImpl::PlannerImpl(const TransformerConfig& c, int64_t hidden) {
  input_ln = register_module("input_ln", torch::nn::LayerNorm(torch::nn::LayerNormOptions({hidden}).eps(1e-5)));
  gpt = register_module("gpt", GPT2(MakeGPT2Options(c, hidden)));
  positions =
      register_module("positions", PositionTable(ParsePositionKind(c.position), c.context, c.max_timestep, hidden));
}

torch::Tensor PlannerImpl::forward(const torch::Tensor& goal, const torch::Tensor& returns, const torch::Tensor& images,
                                   const torch::Tensor& mask, const torch::Tensor& timesteps) {
  const int64_t B = images.size(0), K = images.size(1), H = images.size(2);
  torch::Tensor r = returns, o = images;
  if (auto p = positions(timesteps); p.defined()) {  // [B,K,h]
    r = r + p;
    o = o + p;
  }
  auto steps = torch::stack({r, o}, 2).reshape({B, 2 * K, H});        // [B,2K,h] R_0,o_0,R_1,...
  auto tokens = input_ln(torch::cat({goal.unsqueeze(1), steps}, 1));  // [B,1+2K,h]
  auto step_mask = mask.unsqueeze(2).expand({B, K, 2}).reshape({B, 2 * K});
  auto full_mask = torch::cat({torch::ones({B, 1}, mask.options()), step_mask}, 1);  // [B,1+2K]
  // only the observation tokens o_t (positions 2, 4, ..., 2K) are read out
  return gpt(tokens, full_mask, TokenRows{2, 2, K});  // [B,K,h] at o_t
}

}  // namespace plex::models
