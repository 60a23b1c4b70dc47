#include "plex/models/policy.h"

#include "plex/core/error.h"

namespace plex::models {

LossWeights StageLossWeights(const std::string& stage) {
  if (stage == "ex") return {1, 0, 0, 1};
  if (stage == "pl") return {0, 0, 1, 1};
  if (stage == "ft" || stage == "bc") return {0, 1, 1, 1};
  if (stage == "all") return {1, 1, 1, 1};
  throw UserError("unknown training stage '" + stage + "' (valid: ex | pl | ft | bc | all)");
}

double LossWeights::Of(const std::string& term) const {
  if (term == "grounded") return grounded;
  if (term == "predicted") return predicted;
  if (term == "future") return future;
  if (term == "action") return action;
  throw UserError("unknown loss term '" + term + "' (valid: grounded | predicted | future | action)");
}

std::vector<ComponentSpec> PolicyImpl::Components() const {
  std::vector<ComponentSpec> rows;
  for (const auto& child : named_children()) rows.push_back({child.key(), "", 0, ""});
  for (const auto& p : named_parameters(/*recurse=*/false)) rows.push_back({p.key(), "", 0, ""});
  return rows;
}

}  // namespace plex::models
