#include "datasets/config.h"

namespace plex::datasets {

void DatasetConfig::Validate(const std::string& where) const {
  if (path.empty()) throw UserError(where + ": path is required");
  if (!(weight > 0)) throw UserError(where + ": weight must be > 0, not " + std::to_string(weight));
  if (max_per_task < 0) throw UserError(where + ": max_per_task must be >= 0");
  if (!camera_names.empty() && !image_keys.empty() && camera_names.size() != image_keys.size())
    throw UserError(where + ": camera_names and image_keys must have the same length");
}

void SamplerConfig::Validate(const std::string& where) const {
  if (context < 1) throw UserError(where + ": context must be >= 1");
  if (lookahead < 0) throw UserError(where + ": lookahead must be >= 0");
  if (batch_size < 1) throw UserError(where + ": batch_size must be >= 1");
  if (goal_n < 1) throw UserError(where + ": goal_n must be >= 1");
  if (valid_fraction < 0 || valid_fraction >= 1) throw UserError(where + ": valid_fraction must be in [0, 1)");
  if (!(return_scale > 0)) throw UserError(where + ": return_scale must be > 0, not " + std::to_string(return_scale));
  if (reward_type != "native" && reward_type != "sparse")
    throw UserError(where + ": key 'reward_type': must be native or sparse, got '" + reward_type + "'");
  if (!(return_discount > 0 && return_discount <= 1))
    throw UserError(where + ": key 'return_discount': must be in (0, 1], got " + std::to_string(return_discount));
  if (threads < 0 || prefetch < 1) throw UserError(where + ": threads must be >= 0 and prefetch >= 1");
  for (size_t i = 0; i < datasets.size(); ++i) datasets[i].Validate(where + ": datasets[" + std::to_string(i) + "]");
}

SamplerConfig LoadSamplerConfig(const std::string& file) {
  SamplerConfig c;
  YAML::Node root = LoadYamlNode(file);
  LoadYamlFile(file, root["data"] ? "data" : "", &c);
  c.Validate(file);
  return c;
}

}  // namespace plex::datasets
