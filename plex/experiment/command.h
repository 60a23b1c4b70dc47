// The command line every experiment main shares (experiments/*/main.cc):
//
//   <program> --config FILE.yaml --out DIR [--set key.path=value ...] [--finished-only]
//
// `run(config, overrides, out, flags)` loads and runs the experiment; then <out>/results.md is
// printed. A plex::UserError or a torch error ends with its message and exit status 2.
// `--finished-only` (offered when `finished_only_flag`): write the results of the runs already
// finished, train nothing.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace plex::experiment {

struct ExperimentFlags {
  bool finished_only = false;
};

using ExperimentRun = std::function<void(const std::string& config, const std::vector<std::string>& overrides,
                                         const std::string& out, const ExperimentFlags& flags)>;

int ExperimentCommand(int argc, char** argv, const std::string& program, const std::string& about,
                      const ExperimentRun& run, bool finished_only_flag = false);

}  // namespace plex::experiment
