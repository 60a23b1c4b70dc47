// `plex-envs`: the `plex envs` subcommands in a program without LibTorch, for machines that
// only check, render or generate data.
#include "plex/cli/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"plex-envs: the plex task suites without LibTorch"};
  app.require_subcommand(1);
  std::vector<plex::cli::Command> commands;
  plex::cli::AddEnvsCommands(app, &commands, /*nested=*/false);
  if (const int status = plex::cli::Parse(app, argc, argv, "plex-envs"); status >= 0) return status;
  return plex::cli::Dispatch(commands, "plex-envs");
}
