#include "plex/experiment/command.h"

#include <c10/util/Exception.h>
#include <CLI/CLI.hpp>

#include <iostream>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/distributed/group.h"
#include "plex/distributed/launch.h"
#include "plex/experiment/protocol.h"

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
  int nproc = 0;
  double timeout_s = 3600;
  app.add_option("--nproc", nproc, "run as N local processes, data-parallel (docs/distributed.md)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--timeout", timeout_s, "seconds a rank waits for the others (several processes)")
      ->check(CLI::PositiveNumber);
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
    if (nproc > 1) return distributed::LaunchSelf(nproc);
    // several ranks (torchrun, srun, --nproc): the protocol runs on all of them in step, rank 0
    // writing (plex/experiment/protocol.h); a long timeout, as ranks wait for each other's
    // share of data generation and evaluation
    if (distributed::LaunchFromEnvironment().world_size > 1) {
      distributed::DistributedConfig dc;
      dc.timeout_s = timeout_s;
      UseGroup(distributed::JoinFromEnvironment(dc, "cpu"));
    }
    try {
      run(config, sets, out, flags);
    } catch (const std::exception& e) {
      if (ExperimentGroup()) ExperimentGroup()->ReportFailure(DescribeError(e));
      throw;
    }
    const bool lead = Lead();
    UseGroup(nullptr);
    if (!lead) return 0;  // rank 0 reports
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
