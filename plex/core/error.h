// Errors a user can act on: every message names the file, key, shape or value at fault.
#pragma once

#include <exception>
#include <stdexcept>
#include <string>

namespace plex {

// A problem with user input (config file, command line, data file). The CLI prints the
// message and exits with status 2; library callers catch it like any std::runtime_error.
class UserError : public std::runtime_error {
 public:
  explicit UserError(const std::string& what) : std::runtime_error(what) {}
};

// The text of an exception for a person. LibTorch's errors carry a C++ backtrace
// ("Exception raised from ...", "frame #0: ..."); it is cut off unless debug output was asked
// for (SetDebugOutput, the programs' --debug flag, or PLEX_DEBUG=1).
std::string DescribeError(const std::exception& e);
void SetDebugOutput(bool on);
bool DebugOutput();

}  // namespace plex
