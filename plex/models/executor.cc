#include "plex/models/executor.h"

#include "plex/models/planner.h"

namespace plex::models {

ExecutorImpl::ExecutorImpl(const TransformerConfig& c, const ActionHeadConfig& head, int64_t hidden, int64_t action_dim)
    : context_(c.context) {
  gpt = register_module("gpt", GPT2(MakeGPT2Options(c, hidden)));
  positions =
      register_module("positions", PositionTable(ParsePositionKind(c.position), c.context, c.max_timestep, hidden));
  action_head = register_module("action_head", ActionHead(head, hidden, action_dim));
}

torch::Tensor ExecutorImpl::forward(const torch::Tensor& obs, const torch::Tensor& targets,
                                    const torch::Tensor& actions, const torch::Tensor& mask,
                                    const torch::Tensor& timesteps, bool pos_on_targets, bool last_step_only) {
  const int64_t B = obs.size(0), T = obs.size(1), H = obs.size(2);
  // fold [B,T] into [B*T/C, C] chunks when the planner's window is longer than ours
  const int64_t C = std::min(context_, T);
  TORCH_CHECK(T % C == 0, "executor: window of ", T, " steps is not a multiple of its context ", C);
  const int64_t n = B * (T / C);
  auto fold = [&](const torch::Tensor& t) {
    auto sizes = t.sizes().vec();
    sizes.erase(sizes.begin(), sizes.begin() + 2);
    sizes.insert(sizes.begin(), {n, C});
    return t.reshape(sizes);
  };
  auto o = fold(obs), f = fold(targets), a = fold(actions), m = fold(mask);
  if (auto p = positions(fold(timesteps)); p.defined()) {  // [n,C,h]
    o = o + p;
    a = a + p;
    if (pos_on_targets) f = f + p;
  }
  auto tokens = torch::stack({o, f, a}, 2).reshape({n, 3 * C, H});         // [n,3C,h]
  auto token_mask = m.unsqueeze(2).expand({n, C, 3}).reshape({n, 3 * C});  // [n,3C]
  if (last_step_only && n == B) {  // one chunk per window: only the last target token f_{C-1}
    auto out = gpt(tokens, token_mask, TokenRows{3 * C - 2, 3, 1});  // [B,1,h]
    return action_head(out);                                         // [B,1,P]
  }
  auto out = gpt(tokens, token_mask, TokenRows{1, 3, C});  // [n,C,h] at f_t (positions 1, 4, ...)
  auto raw = action_head(out).reshape({B, T, -1});         // [B,T,P]
  return last_step_only ? raw.narrow(1, T - 1, 1) : raw;
}

}  // namespace plex::models
