#include "plex/core/version.h"

#ifndef PLEX_VERSION
#error "PLEX_VERSION is set by plex/CMakeLists.txt"
#endif

namespace plex {

const char* LibraryVersion() { return "plex-cpp " PLEX_VERSION; }

}  // namespace plex
