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
  } catch (const std::exception& e) {
    // not the user's fault (a MuJoCo or GL failure): say what failed, exit non-zero
    std::cerr << program << ": error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace plex::cli
