#include "plex/core/files.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "plex/core/error.h"

namespace plex {

namespace fs = std::filesystem;

std::string TempPathFor(const std::string& path) { return path + ".tmp-" + std::to_string(::getpid()); }

void WriteAtomically(const std::string& path, const std::function<void(const std::string& tmp)>& write) {
  const std::string tmp = TempPathFor(path);
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    const fs::path parent = fs::path(path).parent_path();
    if (!parent.empty()) {
      fs::create_directories(parent, ec);
      if (ec) throw UserError(path + ": cannot create directory " + parent.string() + ": " + ec.message());
    }
    write(tmp);
    if (fs::is_directory(path)) {
      // a directory cannot be renamed over a non-empty one: move the old one aside first
      const std::string old = path + ".old-" + std::to_string(::getpid());
      fs::remove_all(old, ec);
      fs::rename(path, old, ec);
      if (ec) throw UserError(path + ": cannot move the previous version aside: " + ec.message());
      fs::rename(tmp, path, ec);
      if (ec) {
        fs::rename(old, path);
        throw UserError(path + ": cannot rename " + tmp + " to it: " + ec.message());
      }
      fs::remove_all(old, ec);
    } else {
      fs::rename(tmp, path, ec);
      if (ec) throw UserError(path + ": cannot rename " + tmp + " to it: " + ec.message());
    }
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw UserError(path + ": cannot open " + tmp + " for writing");
    f.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    f.close();
    if (!f) throw UserError(path + ": write to " + tmp + " failed (disk full?)");
  });
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw UserError(path + ": cannot open for reading");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace plex
