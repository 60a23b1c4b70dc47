// The paper's Meta-World generalisation experiment (section 4.1, Figure 2) on our suite.
// Wiring only: the protocol lives in plex/experiment/generalization.h.
//
//   build/experiments/metaworld_generalization/mw_generalization
//       --config experiments/metaworld_generalization/cpu.yaml --out out/mw_cpu   (one command line)
#include "plex/experiment/command.h"
#include "plex/experiment/generalization.h"
#include "plex/models/process.h"

int main(int argc, char** argv) {
  return plex::experiment::ExperimentCommand(
      argc, argv, "mw_generalization", "PLEX Meta-World-style generalisation experiment (paper section 4.1)",
      [](const std::string& config, const std::vector<std::string>& sets, const std::string& out,
         const plex::experiment::ExperimentFlags&) {
        const auto cfg = plex::experiment::LoadGeneralizationConfig(config, sets);
        // threads and allocator are this program's settings; the config requires one thread
        // count for every stage (plex/models/process.h)
        plex::ConfigureProcess(cfg.ex.threads);
        plex::experiment::RunGeneralization(cfg, out);
      });
}
