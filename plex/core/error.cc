#include "plex/core/error.h"

#include <atomic>
#include <cstdlib>
#include <cstring>

namespace plex {

namespace {
std::atomic<int> g_debug{-1};  // -1: not decided yet, read PLEX_DEBUG
}  // namespace

void SetDebugOutput(bool on) { g_debug = on ? 1 : 0; }

bool DebugOutput() {
  if (g_debug < 0) {
    const char* env = std::getenv("PLEX_DEBUG");
    g_debug = env && *env && std::strcmp(env, "0") != 0 ? 1 : 0;
  }
  return g_debug == 1;
}

std::string DescribeError(const std::exception& e) {
  std::string s = e.what();
  if (DebugOutput()) return s;
  for (const char* marker : {"\nException raised from ", "Exception raised from ", "\nframe #0", "\nframe #"}) {
    const size_t at = s.find(marker);
    if (at != std::string::npos) s.erase(at);
  }
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace plex
