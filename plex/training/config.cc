#include "plex/training/config.h"

#include <yaml-cpp/yaml.h>

#include "plex/core/error.h"

namespace plex::training {

namespace {

RunConfig Read(YAML::Node root, const std::string& origin, const std::vector<std::string>& overrides) {
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw UserError(origin + ": expected a map with model / data / train sections");
  for (const auto& o : overrides) ApplyYamlOverride(root, o);
  RunConfig c;
  // the stage's preset tune first, so the file's train.tune keys override single styles
  std::string stage = "ex";
  if (root["train"] && root["train"]["stage"] && root["train"]["stage"].IsScalar())
    stage = root["train"]["stage"].Scalar();
  if (stage == "ex" || stage == "pl" || stage == "ft" || stage == "bc") c.train.tune = StageTune(stage);
  YamlReader reader(root, origin, "");
  c.Serialize(&reader);
  reader.CheckNoUnknownKeys();
  c.Validate(origin);
  return c;
}

}  // namespace

models::TuneConfig StageTune(const std::string& stage) {
  models::TuneConfig t;  // all trainable
  if (stage == "ex") {
    t.planner = "none";
  } else if (stage == "pl") {
    t.image_encoder = "none";
    t.embeddings = "none";
    t.executor = "none";
  } else if (stage == "ft") {
    t.image_encoder = "none";
    t.embeddings = "none";
    t.planner = "last_block";
    t.executor = "none";
  } else if (stage != "bc") {
    throw UserError("train.stage: unknown stage '" + stage + "' (valid: ex, pl, ft, bc)");
  }
  return t;
}

void TrainConfig::Validate(const std::string& where) const {
  auto fail = [&](const std::string& key, const std::string& why) {
    throw UserError(where + ": key 'train." + key + "': " + why);
  };
  if (!(lr > 0)) fail("lr", "must be > 0");
  if (weight_decay < 0) fail("weight_decay", "must be >= 0");
  if (warmup_steps < 0) fail("warmup_steps", "must be >= 0");
  if (iterations < 1) fail("iterations", "must be >= 1");
  if (steps_per_iteration < 1) fail("steps_per_iteration", "must be >= 1");
  if (valid_batches < 0) fail("valid_batches", "must be >= 0");
  if (log_every < 1) fail("log_every", "must be >= 1");
  if (threads < 1) fail("threads", "must be >= 1");
  if (device != "cpu" && device.rfind("cuda", 0) != 0) fail("device", "'" + device + "' (valid: cpu, cuda, cuda:N)");
}

void RunConfig::Validate(const std::string& where) const {
  model.Validate(where);
  data.Validate(where);
  train.Validate(where);
  if (data.datasets.empty()) throw UserError(where + ": key 'data.datasets': no datasets to train on");
  if (model.kind == "plex") {
    if (data.lookahead != model.lookahead)
      throw UserError(where + ": data.lookahead " + std::to_string(data.lookahead) + " differs from model.lookahead " +
                      std::to_string(model.lookahead));
    if (data.context > model.planner.context)
      throw UserError(where + ": data.context " + std::to_string(data.context) + " exceeds model.planner.context " +
                      std::to_string(model.planner.context));
  } else {
    if (data.lookahead != 0)
      throw UserError(where + ": data.lookahead must be 0 for model kind '" + model.kind + "' (no planner)");
    if (data.context > model.planner.context)
      throw UserError(where + ": data.context " + std::to_string(data.context) + " exceeds the model context " +
                      std::to_string(model.planner.context));
  }
}

RunConfig LoadRunConfig(const std::string& file, const std::vector<std::string>& overrides) {
  return Read(LoadYamlNode(file), file, overrides);
}

RunConfig ParseRunConfig(const std::string& yaml, const std::string& origin, const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw UserError(origin + ": " + e.msg);
  }
  return Read(root, origin, overrides);
}

}  // namespace plex::training
