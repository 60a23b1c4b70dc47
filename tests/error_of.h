// The message of the plex::UserError a call throws, for tests that check what a user is told
// (torch-free, shared by every test binary).
#pragma once

#include <functional>
#include <string>

#include "plex/core/error.h"

namespace plex::testing {

// "(no error)" when `f` returns normally; any other exception propagates and fails the test.
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const UserError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace plex::testing
