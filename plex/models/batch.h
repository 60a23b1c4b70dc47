// The tensors every policy consumes. Time-major windows with left padding.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>

namespace plex::models {

using TensorMap = std::map<std::string, torch::Tensor>;

// Observation / goal key for precomputed image-encoder features (the embedding cache of
// datasets/sampling/embedding_cache.h): obs["features"] [B,T,F] and goal["features"] [B,F] replace the
// camera images; PLEX then skips its (frozen) encoder.
inline constexpr const char* kFeaturesKey = "features";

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
  // [B] float, 1 where the sample's action targets are real; undefined = all of them. Mixed
  // batches (video-only data beside visuomotor data) leave the other samples out of the
  // action losses.
  torch::Tensor action_valid;

  int64_t batch_size() const { return mask.size(0); }
  int64_t length() const { return mask.size(1); }
  Batch to(const torch::Device& device) const;
  // mask [B,T] restricted to samples with real action targets (action_valid).
  torch::Tensor ActionLossMask() const;
};

}  // namespace plex::models

namespace plex::models {

// Deployment windows: keeps the last `context` steps and left-pads shorter windows with
// zeros (mask 0, timestep 0), as the reference evaluator does (actions are padded with 0
// there, not with the -10 its training loader uses).
Batch PadWindow(const Batch& window, int64_t context);

}  // namespace plex::models

namespace plex::models {

// Helpers every model uses on its inputs.
// [h] placeholder tiled over time -> [B,T,h] (a view, no copy)
torch::Tensor TileOverTime(const torch::Tensor& placeholder, int64_t B, int64_t T);
// Checks `t` is defined with exactly `want` sizes; `what` names it in the error
// ("PLEX batch: proprio").
void CheckBatchTensor(const torch::Tensor& t, torch::IntArrayRef want, const std::string& what);
// Folds time into the batch for per-frame encoders: each [B,T,...] -> [B*T,...].
// `model` prefixes the error when a tensor does not start with [B,T].
TensorMap FoldTime(const TensorMap& obs, int64_t B, int64_t T, const std::string& model);

}  // namespace plex::models
