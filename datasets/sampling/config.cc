#include "datasets/sampling/config.h"

#include <cmath>
#include <cstdio>

namespace plex::datasets {

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

// `where` is "FILE" or "FILE: datasets[i]"; keys are named as in a run config's data: section
void DatasetConfig::Validate(const std::string& where) const {
  auto fail = [&](const std::string& key, const std::string& why) {
    throw UserError(where + ": key '" + key + "': " + why);
  };
  if (path.empty()) fail("path", "is required");
  if (!(weight > 0) || !std::isfinite(weight)) fail("weight", "must be a finite number > 0, got " + Num(weight));
  if (max_per_task < 0) fail("max_per_task", "must be >= 0, got " + Num(max_per_task));
  if (!camera_names.empty() && !image_keys.empty() && camera_names.size() != image_keys.size())
    fail("camera_names", "has " + std::to_string(camera_names.size()) + " entries, image_keys " +
                             std::to_string(image_keys.size()) + " (one name per key)");
}

void SamplerConfig::Validate(const std::string& where) const {
  auto fail = [&](const std::string& key, const std::string& why) {
    throw UserError(where + ": key 'data." + key + "': " + why);
  };
  if (context < 1) fail("context", "must be >= 1, got " + Num(context));
  if (lookahead < 0) fail("lookahead", "must be >= 0, got " + Num(lookahead));
  if (batch_size < 1) fail("batch_size", "must be >= 1, got " + Num(batch_size));
  if (goal_n < 1) fail("goal_n", "must be >= 1, got " + Num(goal_n));
  if (!(valid_fraction >= 0 && valid_fraction < 1))
    fail("valid_fraction", "must be in [0, 1), got " + Num(valid_fraction));
  if (!(return_scale > 0) || !std::isfinite(return_scale))
    fail("return_scale", "must be a finite number > 0, got " + Num(return_scale));
  if (reward_type != "native" && reward_type != "sparse")
    fail("reward_type", "must be native or sparse, got '" + reward_type + "'");
  if (!(return_discount > 0 && return_discount <= 1))
    fail("return_discount", "must be in (0, 1], got " + Num(return_discount));
  if (threads < 0) fail("threads", "must be >= 0, got " + Num(threads));
  if (prefetch < 1) fail("prefetch", "must be >= 1, got " + Num(prefetch));
  for (size_t i = 0; i < datasets.size(); ++i)
    datasets[i].Validate(where + ": data.datasets[" + std::to_string(i) + "]");
}

SamplerConfig LoadSamplerConfig(const std::string& file) {
  SamplerConfig c;
  YAML::Node root = LoadYamlNode(file);
  LoadYamlFile(file, root.IsMap() && root["data"] ? "data" : "", &c);  // a scalar root has no ["data"]: it throws
  c.Validate(file);
  return c;
}

}  // namespace plex::datasets
