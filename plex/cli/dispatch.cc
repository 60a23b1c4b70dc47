#include <iostream>
#include <stdexcept>

#include "plex/cli/commands.h"
#include "plex/core/error.h"

namespace plex::cli {

int Dispatch(const std::vector<Command>& commands, const char* program) {
  try {
    for (const auto& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const plex::UserError& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return 2;
  }
  return 0;
}

}  // namespace plex::cli
