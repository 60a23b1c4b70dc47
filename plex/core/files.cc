#include "plex/core/files.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "plex/core/error.h"

namespace plex {

namespace fs = std::filesystem;

namespace fault {

void Point(const char* step, const std::string& path) {
  static const char* log = std::getenv("PLEX_FAULT_LOG");
  static const long at = [] {
    const char* s = std::getenv("PLEX_FAULT_AT");
    return s ? std::strtol(s, nullptr, 10) : 0L;
  }();
  if (!log && at <= 0) return;
  static std::atomic<long> counter{0};
  const long count = ++counter;
  if (log) {
    if (FILE* f = std::fopen(log, "a")) {
      std::fprintf(f, "%ld\t%s\t%s\n", count, step, path.c_str());
      std::fclose(f);
    }
  }
  if (count == at) ::kill(::getpid(), SIGKILL);
}

}  // namespace fault

namespace {

// fsync of one file or directory; errors name the output they belong to
void SyncOne(const fs::path& p, bool directory, const std::string& output) {
  const int fd = ::open(p.c_str(), (directory ? O_DIRECTORY : 0) | O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw UserError(output + ": cannot open " + p.string() + " to flush it: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // some file systems cannot fsync a directory (EINVAL); the data files were flushed already
  if (rc != 0 && !(directory && (err == EINVAL || err == ENOTSUP)))
    throw UserError(output + ": cannot flush " + p.string() + " to disk: " + std::strerror(err));
}

void SyncTree(const fs::path& p, const std::string& output) {
  if (fs::is_directory(fs::symlink_status(p))) {
    for (const auto& e : fs::recursive_directory_iterator(p))
      if (e.is_regular_file() || e.is_directory()) SyncOne(e.path(), e.is_directory(), output);
    SyncOne(p, true, output);
  } else {
    SyncOne(p, false, output);
  }
}

fs::path ParentOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

bool ProcessAlive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

// "<base>.tmp-<pid>[ext]" or "<base>.old-<pid>": the base name, the kind and the pid
bool ParseLeftover(const std::string& name, std::string* base, bool* old, long* pid) {
  for (const char* tag : {".tmp-", ".old-"}) {
    const size_t at = name.rfind(tag);
    if (at == std::string::npos || at == 0) continue;
    const char* digits = name.c_str() + at + 5;
    char* end = nullptr;
    const long p = std::strtol(digits, &end, 10);
    if (end == digits || p <= 0) continue;
    *base = name.substr(0, at);
    *old = tag[1] == 'o';
    *pid = p;
    return true;
  }
  return false;
}

// rename a complete, flushed temporary file onto `path`, then flush the directory entry
void Rename(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw UserError(path + ": cannot rename " + tmp + " to it: " + ec.message());
  SyncOne(ParentOf(path), true, path);
  fault::Point("done", path);
}

}  // namespace

std::string TempPathFor(const std::string& path) { return path + ".tmp-" + std::to_string(::getpid()); }

void WriteAtomically(const std::string& path, const std::function<void(const std::string& tmp)>& write,
                     OutputKind kind) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (kind == OutputKind::kFile && fs::is_directory(st))
    throw UserError(path + ": is a directory; give the path of a file to write (nothing was changed)");
  if (kind == OutputKind::kDirectory && fs::exists(st) && !fs::is_directory(st))
    throw UserError(path + ": exists and is not a directory; refusing to replace it (nothing was changed)");
  const std::string tmp = TempPathFor(path);
  fs::remove_all(tmp, ec);
  const fs::path parent = ParentOf(path);
  try {
    fs::create_directories(parent, ec);
    if (ec) throw UserError(path + ": cannot create directory " + parent.string() + ": " + ec.message());
    write(tmp);
    if (!fs::exists(fs::symlink_status(tmp))) throw UserError(path + ": the writer produced nothing at " + tmp);
    SyncTree(tmp, path);
    fault::Point("wrote", path);
    if (fs::is_directory(path)) {
      // a directory cannot be renamed over a non-empty one: move the old one aside first
      const std::string old = path + ".old-" + std::to_string(::getpid());
      fs::remove_all(old, ec);
      fs::rename(path, old, ec);
      if (ec) throw UserError(path + ": cannot move the previous version aside: " + ec.message());
      SyncOne(parent, true, path);
      fault::Point("aside", path);
      fs::rename(tmp, path, ec);
      if (ec) {
        fs::rename(old, path);
        throw UserError(path + ": cannot rename " + tmp + " to it: " + ec.message());
      }
      SyncOne(parent, true, path);
      fault::Point("renamed", path);
      fs::remove_all(old, ec);
      fault::Point("done", path);
    } else {
      Rename(tmp, path);
    }
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

void CommitFile(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw UserError(path + ": is a directory; give the path of a file to write (nothing was changed)");
  SyncOne(tmp, false, path);
  fault::Point("wrote", path);
  Rename(tmp, path);
}

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw UserError(path + ": cannot open " + tmp + " for writing: " + std::strerror(errno));
    f.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    f.close();
    if (!f) throw UserError(path + ": write to " + tmp + " failed (disk full?)");
  });
}

std::vector<std::string> RecoverAtomic(const std::string& dir) {
  std::vector<std::string> said;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return said;
  std::vector<fs::path> olds, stale;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string base;
    bool old = false;
    long pid = 0;
    if (!ParseLeftover(e.path().filename().string(), &base, &old, &pid)) continue;
    if (ProcessAlive(pid) && pid != ::getpid()) continue;  // somebody is writing it now
    (old ? olds : stale).push_back(e.path());
  }
  for (const auto& o : olds) {
    std::string base;
    bool old = false;
    long pid = 0;
    ParseLeftover(o.filename().string(), &base, &old, &pid);
    const fs::path target = o.parent_path() / base;
    if (!fs::exists(fs::symlink_status(target))) {
      // killed between "aside" and "renamed": the previous complete version is the old copy
      fs::rename(o, target, ec);
      if (ec) throw UserError(target.string() + ": cannot restore it from " + o.string() + ": " + ec.message());
      SyncOne(fs::path(dir), true, target.string());
      said.push_back("restored " + target.string() + " from " + o.filename().string() + " (an interrupted write)");
    } else {
      stale.push_back(o);
    }
  }
  for (const auto& s : stale) {
    fs::remove_all(s, ec);
    if (!ec) said.push_back("removed " + s.string() + " (left by an interrupted write)");
  }
  return said;
}

void CheckOutputFile(const std::string& path, const std::vector<std::string>& inputs, const std::string& what) {
  std::error_code ec;
  if (path.empty()) throw UserError(what + ": empty path");
  const fs::path out = fs::weakly_canonical(path, ec);
  for (const auto& in : inputs) {
    if (in.empty() || !fs::exists(in, ec)) continue;
    const fs::path p = fs::weakly_canonical(in, ec);
    // the output would replace the input or a directory holding it, or write into an input directory
    const auto [o, i] = std::mismatch(out.begin(), out.end(), p.begin(), p.end());
    if (o == out.end())
      throw UserError(what + " " + path + ": would overwrite the input " + in + "; choose another output path");
    if (i == p.end() && fs::is_directory(p, ec))
      throw UserError(what + " " + path + ": would write into the input directory " + in +
                      "; choose a path outside it");
  }
  if (fs::is_directory(path, ec))
    throw UserError(what + " " + path + ": is a directory; give the path of a file to write (nothing was changed)");
}

std::string ReadFile(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw UserError(path + ": is a directory, expected a file");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw UserError(path + ": cannot open for reading: " + std::strerror(errno));
  std::ostringstream s;
  s << f.rdbuf();
  if (f.bad()) throw UserError(path + ": read error");
  return s.str();
}

}  // namespace plex
