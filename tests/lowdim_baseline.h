// A small low-dimensional baseline (MLP-BC, BC-RNN) and random batches for it, shared by
// their tests: 5 state values, 3 proprio, 2 actions, hidden 16, deterministic head.
#pragma once

#include <torch/torch.h>

#include <string>

#include "plex/models/batch.h"
#include "plex/models/config.h"

namespace plex::testing {

inline models::ModelConfig LowDimBaselineConfig(const std::string& kind) {
  models::ModelConfig c;
  c.kind = kind;
  c.hidden = 16;
  c.obs.kind = "lowdim";
  c.obs.lowdim_dim = 5;
  c.proprio_dim = 3;
  c.masked = {};
  c.action_dim = 2;
  c.action_head.kind = "deterministic";
  c.action_head.hidden_layers = 0;
  return c;
}

// [B, T] steps of state ~ N(0, 1) [B,T,5], proprio [B,T,3], actions ~ U(-0.8, 0.8) [B,T,2], all real
inline models::Batch RandomLowDimBatch(int64_t B, int64_t T) {
  models::Batch b;
  b.obs["state"] = torch::randn({B, T, 5});
  b.proprio = torch::randn({B, T, 3});
  b.actions = torch::rand({B, T, 2}) * 1.6 - 0.8;
  b.mask = torch::ones({B, T});
  return b;
}

}  // namespace plex::testing
