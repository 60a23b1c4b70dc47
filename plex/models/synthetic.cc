#include "plex/models/synthetic.h"

namespace plex::models {

Batch SyntheticBatch(const ModelConfig& c, int64_t B, uint64_t seed, int64_t steps) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  const int64_t T = steps > 0 ? steps : c.planner.context + (c.kind == "plex" ? c.lookahead : 0);
  auto uniform = [&](std::vector<int64_t> shape) { return torch::rand(shape, gen); };
  Batch b;
  if (c.obs.kind == "image") {
    const int64_t S = c.obs.image.image_size;
    for (const auto& cam : c.obs.image.cameras) {
      b.obs[cam] = torch::randint(0, 256, {B, T, 3, S, S}, gen, torch::kUInt8);
      b.goal[cam] = torch::randint(0, 256, {B, 3, S, S}, gen, torch::kUInt8);
    }
  } else {
    b.obs["state"] = torch::randn({B, T, c.obs.lowdim_dim}, gen);
    b.goal["state"] = torch::randn({B, c.obs.lowdim_dim}, gen);
  }
  if (c.proprio_dim > 0) b.proprio = torch::randn({B, T, c.proprio_dim}, gen);
  b.actions = uniform({B, T, c.action_dim}) * 1.8 - 0.9;  // inside tanh's range
  b.returns = uniform({B, T, 1});
  b.mask = torch::ones({B, T});
  b.timesteps = torch::arange(T, torch::kLong).unsqueeze(0).repeat({B, 1});
  for (int64_t i = 0; i < B; ++i) {
    const int64_t pad = std::min(i, T / 2);
    b.timesteps[i] += 3 * i;
    if (pad == 0) continue;
    using torch::indexing::Slice;
    b.mask.index_put_({i, Slice(0, pad)}, 0.0);
    b.actions.index_put_({i, Slice(0, pad)}, -10.0);
    b.timesteps.index_put_({i, Slice(0, pad)}, 0);
    b.returns.index_put_({i, Slice(0, pad)}, 0.0);
    if (b.proprio.defined()) b.proprio.index_put_({i, Slice(0, pad)}, 0.0);
    for (auto& [k, v] : b.obs) v.index_put_({i, Slice(0, pad)}, 0);
  }
  return b;
}

}  // namespace plex::models
