// Learned position tables added to tokens outside the transformer (the relative variant
// lives inside the attention, see gpt2.h).
//   absolute: a table of `context` vectors indexed by the position inside the window
//   global:   a table of `max_timestep` vectors indexed by the episode timestep (DT)
#pragma once

#include <torch/torch.h>

namespace plex::models {

enum class PositionKind { kRelative, kAbsolute, kGlobal };
PositionKind ParsePositionKind(const std::string& name);

class PositionTableImpl : public torch::nn::Module {
 public:
  PositionTableImpl(PositionKind kind, int64_t context, int64_t max_timestep, int64_t hidden);
  // timesteps [B,T] int64 -> [B,T,h]; undefined for relative. Absolute ignores the values
  // and uses 0..T-1 (T <= context); global checks 0 <= t < max_timestep.
  torch::Tensor forward(const torch::Tensor& timesteps);
  PositionKind kind() const { return kind_; }

  torch::nn::Embedding table{nullptr};

 private:
  PositionKind kind_;
  int64_t rows_;
};
TORCH_MODULE(PositionTable);

}  // namespace plex::models
