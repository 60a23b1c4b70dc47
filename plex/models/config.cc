#include "plex/models/config.h"

#include <algorithm>

namespace plex::models {

void ImageEncoderConfig::Check(ConfigChecker* c) const {
  c->Expect(crop_size <= image_size, "crop_size",
            "must be <= image_size=" + std::to_string(image_size) + ", got " + std::to_string(crop_size));
}

void ImageEncoderConfig::Validate(const std::string& where) const { CheckConfig(*this, where, "model.obs.image"); }

void ObsEncoderConfig::Validate(const std::string& where) const { CheckConfig(*this, where, "model.obs"); }

bool ModelConfig::IsMasked(const std::string& m) const {
  return std::find(masked.begin(), masked.end(), m) != masked.end();
}

namespace {
// `key` ("planner", "executor"): a transformer of a model with `hidden` units
void CheckTransformer(ConfigChecker* c, const std::string& key, const TransformerConfig& t, int hidden) {
  c->Expect(hidden % t.heads == 0, key + ".heads",
            "must divide hidden=" + std::to_string(hidden) + ", got " + std::to_string(t.heads));
  c->Expect(t.position != "relative" || hidden % 2 == 0, key + ".position",
            "relative needs an even hidden size, got hidden=" + std::to_string(hidden));
}
}  // namespace

void ModelConfig::Check(ConfigChecker* c) const {
  CheckTransformer(c, "planner", planner, hidden);
  if (kind == "plex") {
    CheckTransformer(c, "executor", executor, hidden);
    c->Expect(
        planner.context % executor.context == 0, "executor.context",
        "must divide planner.context=" + std::to_string(planner.context) + ", got " + std::to_string(executor.context));
  }
  // the trainer's window check and the deploy policy's history both read planner.context
  if (kind == "bc_rnn")
    c->Expect(planner.context == rnn.horizon, "planner.context",
              "must equal rnn.horizon=" + std::to_string(rnn.horizon) +
                  " for bc_rnn (the window it trains and deploys on), got " + std::to_string(planner.context));
}

void ModelConfig::Validate(const std::string& where) const { CheckConfig(*this, where, "model"); }

ModelConfig LoadModelConfig(const std::string& file) {
  YAML::Node root = LoadYamlNode(file);
  ModelConfig c;
  const std::string key = root.IsMap() && root["model"] ? "model" : "";
  LoadYamlFile(file, key, &c);
  CheckConfig(c, file, key);  // the keys as the file spells them
  return c;
}

}  // namespace plex::models
