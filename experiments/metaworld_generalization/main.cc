// The paper's Meta-World generalisation experiment (section 4.1, Figure 2) on our suite.
// Wiring only: the protocol lives in plex/experiment/generalization.h.
//
//   build/experiments/metaworld_generalization/mw_generalization \
//       --config experiments/metaworld_generalization/cpu.yaml --out out/mw_cpu
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/experiment/generalization.h"

int main(int argc, char** argv) {
  CLI::App app{"PLEX Meta-World-style generalisation experiment (paper section 4.1)"};
  std::string config, out;
  std::vector<std::string> sets;
  app.add_option("--config", config, "experiment YAML (cpu.yaml, paper.yaml, quickstart.yaml)")->required();
  app.add_option("--out", out, "output directory (data, runs, results); a rerun resumes")->required();
  app.add_option("--set", sets, "override a key, e.g. --set seeds=[0] (repeatable)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    const auto cfg = plex::experiment::LoadGeneralizationConfig(config, sets);
    plex::experiment::RunGeneralization(cfg, out);
    std::cout << "\n" << plex::ReadFile(out + "/results.md") << "\nwrote " << out << "/results.{csv,md,png}\n";
  } catch (const plex::UserError& e) {
    std::cerr << "mw_generalization: " << e.what() << "\n";
    return 2;
  } catch (const c10::Error& e) {
    std::cerr << "mw_generalization: " << e.what_without_backtrace() << "\n";
    return 2;
  }
  return 0;
}
