// `plex model-summary`: parameters per component, trainable vs total under the configured
// tune styles, and the correspondence with the authors' implementation.
#pragma once

#include <string>

#include "plex/models/policy.h"

namespace plex::models {

struct SummaryLine {
  std::string component, reference, note;
  int64_t params = 0, trainable = 0, reference_params = 0;
};

struct Summary {
  std::vector<SummaryLine> lines;
  int64_t total = 0, trainable = 0, reference_total = 0;
};

// Every parameter is counted exactly once: by the first row whose prefix matches it
// (rows are listed most specific first); leftovers land in an "(other)" row.
Summary Summarize(const PolicyImpl& policy);
std::string FormatSummary(const Summary& s, const std::string& title);

}  // namespace plex::models
