// The model registry: one line per model kind (see registry.cc). A smoke test builds and
// steps every entry.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "plex/models/policy.h"

namespace plex::models {

struct ModelEntry {
  std::string kind;         // ModelConfig::kind
  std::string description;  // one line for `plex model-summary --list`
  std::function<Policy(const ModelConfig&)> make;
};

const std::vector<ModelEntry>& ModelRegistry();

// Validates `config`, seeds parameter initialisation from config.seed, builds the model
// and applies config.tune. Unknown kinds are a UserError listing the valid ones.
Policy MakePolicy(const ModelConfig& config);

}  // namespace plex::models
