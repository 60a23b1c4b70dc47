// The paper's positional-encoding ablation (section 4.2, Figure 3) on a Robosuite-style suite.
// Wiring only: the protocol lives in plex/experiment/ablation.h.
//
//   build/experiments/robosuite_ablation/rs_ablation
//       --config experiments/robosuite_ablation/cpu.yaml --out out/rs_cpu [--finished-only]   (one command line)
#include "plex/experiment/ablation.h"
#include "plex/experiment/command.h"
#include "plex/models/process.h"

int main(int argc, char** argv) {
  return plex::experiment::ExperimentCommand(
      argc, argv, "rs_ablation", "PLEX positional-encoding ablation (paper section 4.2)",
      [](const std::string& config, const std::vector<std::string>& sets, const std::string& out,
         const plex::experiment::ExperimentFlags& flags) {
        const auto cfg = plex::experiment::LoadAblationConfig(config, sets);
        plex::ConfigureProcess(cfg.train.threads);  // this program's settings (plex/models/process.h)
        plex::experiment::RunAblation(cfg, out, flags.finished_only);
      },
      /*finished_only_flag=*/true);
}
