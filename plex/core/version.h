// The library's version, stamped into every checkpoint, export and run record. It comes from
// project(VERSION) in the top-level CMakeLists.txt. No torch here.
#pragma once

namespace plex {

// "plex-cpp X.Y.Z"
const char* LibraryVersion();

}  // namespace plex
