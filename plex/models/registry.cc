#include "plex/models/registry.h"

#include "plex/core/error.h"
#include "plex/models/bc_rnn.h"
#include "plex/models/decision_transformer.h"
#include "plex/models/mlp_bc.h"
#include "plex/models/plex_model.h"

namespace plex::models {

const std::vector<ModelEntry>& ModelRegistry() {
  static const std::vector<ModelEntry> entries = {
      {"plex", "PLEX planner-executor (Thomas et al. 2023)",
       [](const ModelConfig& c) -> Policy { return std::make_shared<PlexModelImpl>(c); }},
      {"dt", "Decision Transformer baseline (returns optional)",
       [](const ModelConfig& c) -> Policy { return std::make_shared<DecisionTransformerImpl>(c); }},
      {"mlp_bc", "MLP behaviour cloning baseline",
       [](const ModelConfig& c) -> Policy { return std::make_shared<MlpBcImpl>(c); }},
      {"bc_rnn", "Robomimic's BC-RNN baseline (LSTM over the window)",
       [](const ModelConfig& c) -> Policy { return std::make_shared<BcRnnImpl>(c); }},
  };
  return entries;
}

Policy MakePolicy(const ModelConfig& config) {
  config.Validate("model config");
  for (const auto& e : ModelRegistry()) {
    if (e.kind != config.kind) continue;
    torch::manual_seed(config.seed);  // parameter init is a function of the config
    Policy p = e.make(config);
    p->ApplyTune(config.tune);
    return p;
  }
  std::string valid;
  for (const auto& e : ModelRegistry()) valid += (valid.empty() ? "" : " | ") + e.kind;
  throw UserError("model.kind: unknown model '" + config.kind + "' (valid: " + valid + ")");
}

}  // namespace plex::models
