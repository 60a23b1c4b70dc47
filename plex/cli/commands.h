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

// frames_cmd.cc: `plex frames --data PATH` (datasets/io/frame_file.h).
void AddFramesCommands(CLI::App& app, std::vector<Command>* out);

// export_cmd.cc: `plex export CHECKPOINT_DIR --out policy.pt` (plex/export/torchscript.h).
void AddExportCommands(CLI::App& app, std::vector<Command>* out);

// reference_cmd.cc: `plex import-reference` / `plex export-reference` (plex/export/reference_checkpoint.h).
void AddReferenceCommands(CLI::App& app, std::vector<Command>* out);

// train_cmd.cc: `plex train` (plex/training).
void AddTrainCommands(CLI::App& app, std::vector<Command>* out);
// eval_cmd.cc: `plex eval CHECKPOINT_DIR --task T ...` (plex/eval/evaluator.h).
void AddEvalCommands(CLI::App& app, std::vector<Command>* out);

// Number checks for options, with bounds a person can read (CLI11's own print DBL_MAX in
// full) and no nan or inf. Integers and floating-point options alike.
CLI::Validator NonNegative();                  // finite, >= 0
CLI::Validator Positive();                     // finite, > 0
CLI::Validator InRange(double lo, double hi);  // finite, in [lo, hi]
// An integer option: a whole number in [lo, hi] (CLI11 alone says only "Could not convert").
CLI::Validator WholeNumber(long long lo, long long hi = 2147483647);
// A seed: a whole number 0..18446744073709551615 written without a sign (CLI11 would wrap -1).
CLI::Validator Seed();

// Parses the command line; -1 when a command is to run, else the exit status (0 after --help,
// 2 for a parse error). An unknown command word is named with the list of commands.
int Parse(CLI::App& app, int argc, char** argv, const char* program);

// Runs the parsed command of `commands`; returns the exit status (2 for user errors).
int Dispatch(const std::vector<Command>& commands, const char* program);

}  // namespace plex::cli
