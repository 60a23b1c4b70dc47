// Outputs are written under a temporary name and renamed into place, so an interrupted run
// never leaves a half-written checkpoint, dataset, table or picture behind. No torch here.
#pragma once

#include <functional>
#include <string>

namespace plex {

// "<path>.tmp-<pid>": unique per process, next to `path` so the rename stays on one file system.
std::string TempPathFor(const std::string& path);

// Calls `write(tmp)` to produce the file (or directory) at a temporary path, then renames it
// onto `path`. An existing directory at `path` is replaced (moved aside, then removed). On any
// exception the temporary is removed and the exception propagates; errors name `path`.
void WriteAtomically(const std::string& path, const std::function<void(const std::string& tmp)>& write);

// WriteAtomically for a whole text or binary file.
void WriteFileAtomic(const std::string& path, const std::string& contents);

// Reads a whole file; UserError naming it when it cannot be read.
std::string ReadFile(const std::string& path);

}  // namespace plex
