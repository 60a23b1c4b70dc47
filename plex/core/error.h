// Errors a user can act on: every message names the file, key, shape or value at fault.
#pragma once

#include <stdexcept>
#include <string>

namespace plex {

// A problem with user input (config file, command line, data file). The CLI prints the
// message and exits with status 2; library callers catch it like any std::runtime_error.
class UserError : public std::runtime_error {
 public:
  explicit UserError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace plex
