#include "plex/training/config.h"

#include <yaml-cpp/yaml.h>

#include "plex/core/error.h"

namespace plex::training {

namespace {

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
  c.Validate(origin);  // the whole file: model.*, data.*, train.*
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

void TrainConfig::Check(ConfigChecker* c) const {
  c->Expect(device == "cpu" || device.rfind("cuda", 0) == 0, "device",
            "invalid value '" + device + "' (valid: cpu | cuda | cuda:N)");
}

void TrainConfig::Validate(const std::string& where) const { CheckConfig(*this, where, "train"); }

void RunConfig::Check(ConfigChecker* c) const {
  c->Expect(!data.datasets.empty(), "data.datasets", "no datasets to train on");
  const std::string context = std::to_string(model.planner.context);
  if (model.kind == "plex") {
    c->Expect(
        data.lookahead == model.lookahead, "data.lookahead",
        "must equal model.lookahead=" + std::to_string(model.lookahead) + ", got " + std::to_string(data.lookahead));
    c->Expect(data.context <= model.planner.context, "data.context",
              "must be <= model.planner.context=" + context + ", got " + std::to_string(data.context));
  } else {
    c->Expect(data.lookahead == 0, "data.lookahead",
              "must be 0 for model kind '" + model.kind + "' (no planner), got " + std::to_string(data.lookahead));
    c->Expect(
        data.context <= model.planner.context, "data.context",
        "must be <= the model context (model.planner.context=" + context + "), got " + std::to_string(data.context));
  }
}

void RunConfig::Validate(const std::string& where) const { CheckConfig(*this, where, ""); }

RunConfig LoadRunConfig(const std::string& file, const std::vector<std::string>& overrides) {
  return Read(LoadYamlNode(file), file, overrides);
}

RunConfig ParseRunConfig(const std::string& yaml, const std::string& origin,
                         const std::vector<std::string>& overrides) {
  return Read(ParseYaml(yaml, origin), origin, overrides);
}

}  // namespace plex::training
