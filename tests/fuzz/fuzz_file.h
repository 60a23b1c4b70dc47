// Shared by the fuzz targets whose code under test reads a path, not bytes (HDF5, torch.save,
// YAML files): each input is written to a file in a directory of this process's own
// (/dev/shm when it exists: no disk I/O per input), so parallel fuzzers (-jobs, -fork) never
// share one. It is removed at a normal exit; a crash leaves it behind (a few KB).
#pragma once

#include <stdlib.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace plex::fuzz {

inline const std::string& TempDir() {
  // never destroyed: the atexit handler below runs after the static destructors
  static const std::string& dir = *[] {
    std::string base =
        std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path().string();
    auto* templ = new std::string(base + "/plex-fuzz-XXXXXX");
    if (!mkdtemp(templ->data())) __builtin_trap();
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(TempDir(), ec);
    });
    return templ;
  }();
  return dir;
}

// Writes `data` to TempDir()/name and returns the path. The old file is unlinked first, so a
// library that caches open files by inode (HDF5 does) never sees the previous input.
inline std::string WriteInput(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = TempDir() + "/" + name;
  ::unlink(path.c_str());
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) __builtin_trap();
  if (size && std::fwrite(data, 1, size, f) != size) __builtin_trap();
  std::fclose(f);
  return path;
}

// Bytes of an array of `shape` with `item`-byte elements, saturated at 2^64 (HDF5 dimensions
// are unsigned 64-bit, so a hostile file can declare any of them). Readers allocate what a
// file declares; the targets read only what fits their memory budget.
inline unsigned __int128 DeclaredBytes(const std::vector<int64_t>& shape, uint64_t item) {
  unsigned __int128 n = item;
  for (int64_t d : shape) {
    n *= static_cast<uint64_t>(d);  // a dimension past 2^63 comes back negative: the cast restores it
    if (n > (static_cast<unsigned __int128>(1) << 64)) n = static_cast<unsigned __int128>(1) << 64;
  }
  return n;
}

// Most a target reads per call: fill values of a declared array are real work to read.
inline constexpr uint64_t kReadBudget = 4u << 20;

// Whether `n` elements of `item` bytes each overflow a signed 64-bit byte count (what the
// readers compute sizes in).
inline bool OverflowsInt64(const std::vector<int64_t>& shape, uint64_t item) {
  return DeclaredBytes(shape, item) > static_cast<unsigned __int128>(INT64_MAX);
}

}  // namespace plex::fuzz
