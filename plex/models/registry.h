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
//
// The seeding is torch::manual_seed(config.seed), and it is left in place on return: torch's
// default generator then continues the stream that built the model. That is process-wide
// state, and callers rely on it: a model trained right after MakePolicy draws its dropout
// masks from it (`plex overfit`, tests/models/plex_behaviour_test.cc SameSeedSameTrainingCurveOnCpu:
// "dropout follows config.seed"), and tests draw their inputs from it. Saving and restoring
// the generator here would change all of those draws; the Trainer does not depend on it (it
// reseeds the dropout stream from train.seed after building the model).
Policy MakePolicy(const ModelConfig& config);

}  // namespace plex::models
