// The tensors every policy consumes. Time-major windows with left padding.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>

namespace plex::models {

using TensorMap = std::map<std::string, torch::Tensor>;

struct Batch {
  // observations: camera name -> [B,T,3,H,W] uint8 (or float in 0..255), or "state" ->
  // [B,T,F] for low-dim models
  TensorMap obs;
  // goal / task specification: camera name -> [B,3,H,W], or "state" -> [B,F]; PLEX only
  TensorMap goal;
  torch::Tensor proprio;    // [B,T,P] or undefined (then the placeholder is used)
  torch::Tensor actions;    // [B,T,A]; targets, and the executor's action tokens when not masked
  torch::Tensor returns;    // [B,T,1] returns-to-go, only with condition_on_returns
  torch::Tensor mask;       // [B,T] float, 1 = real step, 0 = left padding
  torch::Tensor timesteps;  // [B,T] int64 episode timesteps (global position encoding)

  int64_t batch_size() const { return mask.size(0); }
  int64_t length() const { return mask.size(1); }
  Batch to(const torch::Device& device) const;
};

}  // namespace plex::models

namespace plex::models {

// Deployment windows: keeps the last `context` steps and left-pads shorter windows with
// zeros (mask 0, timestep 0), as the reference evaluator does (actions are padded with 0
// there, not with the -10 its training loader uses).
Batch PadWindow(const Batch& window, int64_t context);

}  // namespace plex::models
