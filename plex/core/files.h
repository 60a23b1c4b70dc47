// Outputs are written under a temporary name, flushed to disk and renamed into place, so an
// interrupted run (a kill, a power cut) never leaves a half-written checkpoint, dataset, table
// or picture under its final name. Every write of the project goes through WriteAtomically.
// No torch here.
//
// Fault injection, for the tests that interrupt a run at every write: each step of an atomic
// write is a numbered fault point ("wrote" the temporary, "aside" the old directory,
// "renamed", "done"). PLEX_FAULT_LOG=FILE appends one line per point reached
// ("<n>\t<step>\t<path>"); PLEX_FAULT_AT=N kills the process (SIGKILL) at point N.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace plex {

// What an atomic write produces. An existing path of the other kind is never replaced, so a
// user's directory is not deleted because a file was asked for (and the other way round).
enum class OutputKind { kFile, kDirectory };

// "<path>.tmp-<pid>": unique per process, next to `path` so the rename stays on one file system.
std::string TempPathFor(const std::string& path);

// Calls `write(tmp)` to produce the file (or directory) at a temporary path, fsyncs it (every
// file of a directory), renames it onto `path` and fsyncs the parent directory. An existing
// directory at `path` (kDirectory) is moved aside to "<path>.old-<pid>" first and removed after
// the rename; RecoverAtomic undoes a kill between the two renames. On any exception the
// temporary is removed and the exception propagates; errors name `path`.
void WriteAtomically(const std::string& path, const std::function<void(const std::string& tmp)>& write,
                     OutputKind kind = OutputKind::kFile);

// The last step of an atomic file write whose temporary was produced elsewhere (an HDF5 file
// written incrementally): fsync `tmp`, rename it onto `path`, fsync the directory.
void CommitFile(const std::string& tmp, const std::string& path);

// WriteAtomically for a whole text or binary file.
void WriteFileAtomic(const std::string& path, const std::string& contents);

// Makes whole again what killed atomic writes left in `dir`: a "<name>.old-<pid>" whose <name>
// is missing (killed between the two renames of a directory replacement) is renamed back, and
// the temporaries and old copies of processes no longer running are removed. Returns one line
// per action, for the caller to print.
std::vector<std::string> RecoverAtomic(const std::string& dir);

// Refuses an output file path before any work is done: an existing directory (a file was asked
// for), a path that is one of `inputs` or contains one of them, or a path inside an input
// directory. `what` names the option ("--out", "--json") in the message.
void CheckOutputFile(const std::string& path, const std::vector<std::string>& inputs, const std::string& what);

// Reads a whole file; UserError naming it when it cannot be read.
std::string ReadFile(const std::string& path);

namespace fault {
// A numbered fault point (see the top of this file); a no-op unless PLEX_FAULT_* is set.
void Point(const char* step, const std::string& path);
}  // namespace fault

}  // namespace plex
