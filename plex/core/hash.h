// The project's one content hash (FNV-1a, 64 bit) and one seed mixer (splitmix64). FNV-1a is
// not cryptographic: it finds corruption (a flipped byte, a truncated file) and tells datasets
// and caches apart, which is all it is used for. No torch here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace plex {

class Fnv1a64 {
 public:
  static constexpr uint64_t kOffset = 14695981039346656037ull;  // 0xcbf29ce484222325
  static constexpr uint64_t kPrime = 1099511628211ull;

  explicit Fnv1a64(uint64_t state = kOffset) : state_(state) {}
  void Add(const void* data, size_t n) {
    const auto* c = static_cast<const unsigned char*>(data);
    uint64_t h = state_;
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * kPrime;
    state_ = h;
  }
  void Add(std::string_view s) { Add(s.data(), s.size()); }
  // a string followed by a NUL, so that ("ab", "c") and ("a", "bc") hash differently
  void AddField(std::string_view s) {
    Add(s);
    Add("", 1);
  }
  uint64_t value() const { return state_; }
  std::string Hex() const;

 private:
  uint64_t state_;
};

// The seeds of generated episodes and of the sampler's per-task draws hash names with FNV-1a
// started from 1469598103934665603, the offset basis with its last digit lost, as the first
// versions wrote it. It mixes as well; it stays because every generated dataset and batch
// derives from it, and another value would change every recorded result.
inline uint64_t SeedHash(std::string_view s) {
  Fnv1a64 h(1469598103934665603ull);
  h.Add(s);
  return h.value();
}

inline uint64_t HashFnv1a64(std::string_view s) {
  Fnv1a64 h;
  h.Add(s);
  return h.value();
}

// FNV-1a 64 of a file's bytes as 16 hex digits; UserError naming the file if it cannot be read.
std::string HashFileFnv1a64(const std::string& path);

// 16 lower-case hex digits.
std::string Hex64(uint64_t v);

// splitmix64's output function: nearby inputs (seeds, indices) give unrelated outputs.
inline uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace plex
