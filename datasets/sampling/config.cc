#include "datasets/sampling/config.h"

namespace plex::datasets {

void DatasetConfig::Check(ConfigChecker* c) const {
  c->Expect(camera_names.empty() || image_keys.empty() || camera_names.size() == image_keys.size(), "camera_names",
            "has " + std::to_string(camera_names.size()) + " entries, image_keys " + std::to_string(image_keys.size()) +
                " (one name per key)");
}

void DatasetConfig::Validate(const std::string& where) const { CheckConfig(*this, where, ""); }

void SamplerConfig::Validate(const std::string& where) const { CheckConfig(*this, where, "data"); }

SamplerConfig LoadSamplerConfig(const std::string& file) {
  SamplerConfig c;
  YAML::Node root = LoadYamlNode(file);
  const std::string key = root.IsMap() && root["data"] ? "data" : "";  // a scalar root has no ["data"]: it throws
  LoadYamlFile(file, key, &c);
  CheckConfig(c, file, key);  // the keys as the file spells them
  return c;
}

}  // namespace plex::datasets
