// Subcommand groups of the `plex` program. Each Add*Commands registers its subcommands on
// `app` and appends what to run when one of them was parsed; main() dispatches and turns
// plex::UserError into a one-line message and exit status 2.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <vector>

namespace plex::cli {

struct Command {
  CLI::App* app;
  std::function<int()> run;
};

// envs_cmd.cc: `plex envs list|check|render`; with nested = false the three commands go
// directly on `app` (the torch-free `plex-envs` program).
void AddEnvsCommands(CLI::App& app, std::vector<Command>* out, bool nested = true);

// data_cmd.cc: `plex data inspect|...` and `plex gen-data` (datasets/).
void AddDataCommands(CLI::App& app, std::vector<Command>* out);

// export_cmd.cc: `plex export CHECKPOINT_DIR --out policy.pt` (plex/export/torchscript.h).
void AddExportCommands(CLI::App& app, std::vector<Command>* out);

// reference_cmd.cc: `plex import-reference` / `plex export-reference` (plex/export/reference_checkpoint.h).
void AddReferenceCommands(CLI::App& app, std::vector<Command>* out);

// train_cmd.cc: `plex train` (plex/training).
void AddTrainCommands(CLI::App& app, std::vector<Command>* out);
// eval_cmd.cc: `plex eval CHECKPOINT_DIR --task T ...` (plex/eval/evaluator.h).
void AddEvalCommands(CLI::App& app, std::vector<Command>* out);

// Runs the parsed command of `commands`; returns the exit status (2 for user errors).
int Dispatch(const std::vector<Command>& commands, const char* program);

}  // namespace plex::cli
