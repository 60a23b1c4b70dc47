#include "plex/core/hash.h"

#include <cstdio>
#include <fstream>
#include <vector>

#include "plex/core/error.h"

namespace plex {

std::string Hex64(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string Fnv1a64::Hex() const { return Hex64(state_); }

std::string HashFileFnv1a64(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw UserError(path + ": cannot open for hashing");
  Fnv1a64 h;
  std::vector<char> buf(1 << 20);
  while (f) {
    f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h.Add(buf.data(), static_cast<size_t>(f.gcount()));
  }
  if (f.bad()) throw UserError(path + ": read error while hashing");
  return h.Hex();
}

}  // namespace plex
