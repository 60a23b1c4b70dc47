#include "plex/models/position.h"

#include "plex/core/error.h"

namespace plex::models {

PositionKind ParsePositionKind(const std::string& name) {
  if (name == "relative") return PositionKind::kRelative;
  if (name == "absolute") return PositionKind::kAbsolute;
  if (name == "global") return PositionKind::kGlobal;
  throw UserError("unknown position encoding '" + name + "' (valid: relative | absolute | global)");
}

PositionTableImpl::PositionTableImpl(PositionKind kind, int64_t context, int64_t max_timestep, int64_t hidden)
    : kind_(kind), rows_(kind == PositionKind::kAbsolute ? context : max_timestep) {
  if (kind != PositionKind::kRelative) table = register_module("table", torch::nn::Embedding(rows_, hidden));
}

torch::Tensor PositionTableImpl::forward(const torch::Tensor& timesteps) {
  if (kind_ == PositionKind::kRelative) return {};
  const int64_t B = timesteps.size(0), T = timesteps.size(1);
  if (kind_ == PositionKind::kAbsolute) {
    TORCH_CHECK(T <= rows_, "absolute position table has ", rows_, " rows, window has ", T, " steps");
    auto pos = torch::arange(T, timesteps.options().dtype(torch::kLong));  // [T]
    return table(pos).unsqueeze(0).expand({B, T, table->weight.size(1)});  // [B,T,h]
  }
  auto t = timesteps.to(torch::kLong);
  TORCH_CHECK(t.numel() == 0 || (t.min().item<int64_t>() >= 0 && t.max().item<int64_t>() < rows_),
              "global position encoding: timesteps must be in [0, ", rows_, "), got [", t.min().item<int64_t>(), ", ",
              t.max().item<int64_t>(), "]");
  return table(t);  // [B,T,h]
}

}  // namespace plex::models
