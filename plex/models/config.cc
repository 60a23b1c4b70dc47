#include "plex/models/config.h"

#include <algorithm>

namespace plex::models {
namespace {
[[noreturn]] void Bad(const std::string& where, const std::string& key, const std::string& why) {
  throw UserError(where + ": key '" + key + "': " + why);
}
}  // namespace

void ImageEncoderConfig::Validate(const std::string& w) const {
  if (cameras.empty()) Bad(w, "obs.image.cameras", "needs at least one camera");
  if (image_size < 8) Bad(w, "obs.image.image_size", "must be >= 8, got " + std::to_string(image_size));
  if (crop_size < 1 || crop_size > image_size)
    Bad(w, "obs.image.crop_size",
        "must be in [1, image_size=" + std::to_string(image_size) + "], got " + std::to_string(crop_size));
  if (keypoints < 1) Bad(w, "obs.image.keypoints", "must be >= 1");
  if (feature_dim < 1) Bad(w, "obs.image.feature_dim", "must be >= 1");
  if (light_channels < 1) Bad(w, "obs.image.light_channels", "must be >= 1");
  if (trunk == "torchscript" && torchscript_path.empty())
    Bad(w, "obs.image.torchscript_path", "required when trunk = torchscript");
}

void ObsEncoderConfig::Validate(const std::string& w) const {
  if (kind == "image") image.Validate(w);
  if (kind == "lowdim") {
    if (lowdim_dim < 1) Bad(w, "obs.lowdim_dim", "must be >= 1 when kind = lowdim");
    if (lowdim_encoder == "mlp" && lowdim_hidden.empty())
      Bad(w, "obs.lowdim_hidden", "needs at least one size when lowdim_encoder = mlp");
  }
}

void TransformerConfig::Validate(const std::string& w, int hidden) const {
  if (layers < 1) Bad(w, "layers", "must be >= 1, got " + std::to_string(layers));
  if (heads < 1 || hidden % heads != 0)
    Bad(w, "heads", "must divide hidden=" + std::to_string(hidden) + ", got " + std::to_string(heads));
  if (position == "relative" && hidden % 2 != 0) Bad(w, "position", "relative needs an even hidden size");
  if (context < 1) Bad(w, "context", "must be >= 1, got " + std::to_string(context));
  if (max_timestep < 1) Bad(w, "max_timestep", "must be >= 1");
  for (auto [k, v] :
       {std::pair{"resid_dropout", resid_dropout}, {"attn_dropout", attn_dropout}, {"embd_dropout", embd_dropout}})
    if (v < 0 || v >= 1) Bad(w, k, "must be in [0, 1), got " + std::to_string(v));
}

void ActionHeadConfig::Validate(const std::string& w) const {
  if (hidden_layers < 0) Bad(w, "action_head.hidden_layers", "must be >= 0");
  if (modes < 1) Bad(w, "action_head.modes", "must be >= 1");
  if (min_std <= 0) Bad(w, "action_head.min_std", "must be > 0");
}

void RnnConfig::Validate(const std::string& w) const {
  if (layers < 1) Bad(w, "rnn.layers", "must be >= 1, got " + std::to_string(layers));
  if (hidden < 1) Bad(w, "rnn.hidden", "must be >= 1, got " + std::to_string(hidden));
  if (horizon < 1) Bad(w, "rnn.horizon", "must be >= 1, got " + std::to_string(horizon));
}

bool ModelConfig::IsMasked(const std::string& m) const {
  return std::find(masked.begin(), masked.end(), m) != masked.end();
}

void ModelConfig::Validate(const std::string& w) const {
  if (hidden < 2) Bad(w, "hidden", "must be >= 2, got " + std::to_string(hidden));
  obs.Validate(w);
  if (proprio_dim < 0) Bad(w, "proprio_dim", "must be >= 0");
  if (action_dim < 1) Bad(w, "action_dim", "must be >= 1");
  for (const auto& m : masked)
    if (m != "proprio" && m != "action") Bad(w, "masked", "unknown modality '" + m + "' (valid: proprio, action)");
  if (lookahead < 1) Bad(w, "lookahead", "must be >= 1");
  planner.Validate(w + ": planner", hidden);
  if (kind == "plex") {
    executor.Validate(w + ": executor", hidden);
    if (planner.context % executor.context != 0)
      Bad(w, "executor.context",
          "must divide planner.context=" + std::to_string(planner.context) + ", got " +
              std::to_string(executor.context));
  }
  action_head.Validate(w);
  if (kind == "mlp_bc" && mlp_hidden.empty()) Bad(w, "mlp_hidden", "needs at least one layer");
  if (kind == "bc_rnn") {
    rnn.Validate(w);
    // the trainer's window check and the deploy policy's history both read planner.context
    if (planner.context != rnn.horizon)
      Bad(w, "planner.context",
          "must equal rnn.horizon=" + std::to_string(rnn.horizon) +
              " for bc_rnn (the window it trains and deploys on), got " + std::to_string(planner.context));
  }
}

ModelConfig LoadModelConfig(const std::string& file) {
  YAML::Node root = LoadYamlNode(file);
  ModelConfig c;
  const bool nested = root.IsMap() && root["model"];
  LoadYamlFile(file, nested ? "model" : "", &c);
  c.Validate(file);
  return c;
}

}  // namespace plex::models
