#include "plex/training/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>

#include "plex/core/error.h"

namespace plex::training {

namespace {

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string NodeKind(const YAML::Node& n) {
  if (n.IsSequence()) return "a list";
  if (n.IsScalar()) return "the scalar '" + n.Scalar().substr(0, 40) + "'";
  return "something else";
}

RunConfig Read(YAML::Node root, const std::string& file, const std::vector<std::string>& overrides) {
  if (!root || root.IsNull())
    throw UserError(file + ": the file is empty (expected a map with model / data / train sections)");
  if (!root.IsMap())
    throw UserError(file + ": expected a map with model / data / train sections, found " + NodeKind(root));
  for (const auto& o : overrides) ApplyYamlOverride(root, o);
  // an error may come from an override rather than the file: name both
  std::string origin = file;
  if (!overrides.empty()) {
    origin += " (with --set";
    for (const auto& o : overrides) origin += " " + o;
    origin += ")";
  }
  RunConfig c;
  // the stage's preset tune first, so the file's train.tune keys override single styles
  std::string stage = "ex";
  // IsMap first: operator[] throws on a scalar and turns a sequence into a map
  if (root["train"] && root["train"].IsMap() && root["train"]["stage"] && root["train"]["stage"].IsScalar())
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
  auto got = [](double v) { return ", got " + FormatNumber(v); };
  if (!(lr > 0) || !std::isfinite(lr)) fail("lr", "must be a finite number > 0" + got(lr));
  if (!(weight_decay >= 0)) fail("weight_decay", "must be >= 0" + got(weight_decay));
  if (warmup_steps < 0) fail("warmup_steps", "must be >= 0" + got(warmup_steps));
  if (iterations < 1) fail("iterations", "must be >= 1" + got(iterations));
  if (steps_per_iteration < 1) fail("steps_per_iteration", "must be >= 1" + got(steps_per_iteration));
  if (valid_batches < 0) fail("valid_batches", "must be >= 0" + got(valid_batches));
  if (log_every < 1) fail("log_every", "must be >= 1" + got(log_every));
  if (threads < 1) fail("threads", "must be >= 1" + got(threads));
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

RunConfig ParseRunConfig(const std::string& yaml, const std::string& origin,
                         const std::vector<std::string>& overrides) {
  return Read(ParseYaml(yaml, origin), origin, overrides);
}

}  // namespace plex::training
