#include "plex/experiment/command.h"

#include <c10/util/Exception.h>
#include <CLI/CLI.hpp>

#include <iostream>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/distributed/launch.h"

namespace plex::experiment {

int ExperimentCommand(int argc, char** argv, const std::string& program, const std::string& about,
                      const ExperimentRun& run, bool finished_only_flag) {
  CLI::App app{about};
  std::string config, out;
  std::vector<std::string> sets;
  app.add_option("--config", config, "experiment YAML (quickstart.yaml, cpu.yaml, paper.yaml)")->required();
  app.add_option("--out", out, "output directory (data, runs, results); a rerun resumes")->required();
  app.add_option("--set", sets, "override a key, e.g. --set seeds=[0] (repeatable)");
  bool debug = false;
  app.add_flag("--debug", debug, "show LibTorch's C++ backtraces in error messages");
  ExperimentFlags flags;
  if (finished_only_flag)
    app.add_flag("--finished-only", flags.finished_only,
                 "write the results of the runs already finished; generate and train nothing");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (debug) SetDebugOutput(true);
  try {
    // The protocols train, evaluate and write tables from one process; started as several ranks
    // each would run the whole experiment into the same directory (docs/distributed.md).
    if (const auto l = distributed::LaunchFromEnvironment(); l.world_size > 1)
      throw UserError("started as rank " + std::to_string(l.rank) + " of " + std::to_string(l.world_size) + " (" +
                      l.source + "): the experiment programs run as one process; train a stage data-parallel " +
                      "with `plex train --nproc N` (docs/distributed.md)");
    run(config, sets, out, flags);
    std::cout << "\n" << ReadFile(out + "/results.md") << "\nwrote " << out << "/results.{csv,md,png}\n";
  } catch (const UserError& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return 2;
  } catch (const c10::Error& e) {
    std::cerr << program << ": " << (DebugOutput() ? e.what() : e.what_without_backtrace()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    // anything else still ends with the cause and a non-zero status, never an abort
    std::cerr << program << ": error: " << DescribeError(e) << "\n";
    return 1;
  } catch (...) {
    std::cerr << program << ": error: an unknown exception\n";
    return 1;
  }
  return 0;
}

}  // namespace plex::experiment
