// The command line every experiment main shares (experiments/*/main.cc):
//
//   <program> --config FILE.yaml --out DIR [--set key.path=value ...]
//
// `run(config, overrides, out)` loads and runs the experiment; then <out>/results.md is
// printed. A plex::UserError or a torch error ends with its message and exit status 2.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace plex::experiment {

using ExperimentRun =
    std::function<void(const std::string& config, const std::vector<std::string>& overrides, const std::string& out)>;

int ExperimentCommand(int argc, char** argv, const std::string& program, const std::string& about,
                      const ExperimentRun& run);

}  // namespace plex::experiment
