// libFuzzer target: the frame-file reader (datasets/io/frame_file.h) as a lazy store uses it:
// open a file of arbitrary bytes (prefix, header size, checksum, body, layout against the file
// size), check its source, read frames. Each input is tried twice: as it is, and with the
// header checksum recomputed, so that mutations get past the checksum into the body parser
// (almost every mutated input fails the checksum otherwise). It must open or throw
// plex::UserError; a crash, leak, hang or sanitizer report is a bug, and so is a file that
// opens with offsets, counts or checksums that do not fit it.
// Corpus seeds: tests/fuzz/make-seeds.sh (`plex frames` of gen-data files).
#include <sys/stat.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/io/frame_file.h"
#include "plex/core/error.h"
#include "plex/core/hash.h"
#include "tests/fuzz/fuzz_file.h"

namespace {

namespace ds = plex::datasets;

uint64_t Get64(const std::string& b, size_t at) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(b[at + i])) << (8 * i);
  return v;
}

// The checksum as the format defines it: FNV-1a 64 of the header, its own bytes [24, 32) as zeros.
void FixChecksum(std::string* b) {
  if (b->size() < ds::kFramePrefixBytes) return;
  const size_t end = static_cast<size_t>(std::min<uint64_t>(Get64(*b, 16), b->size()));
  if (end < ds::kFramePrefixBytes) return;
  for (int i = 0; i < 8; ++i) (*b)[24 + i] = 0;
  plex::Fnv1a64 f;
  f.Add(b->data(), end);
  const uint64_t sum = f.value();
  for (int i = 0; i < 8; ++i) (*b)[24 + i] = static_cast<char>(sum >> (8 * i));
}

void Try(const std::string& bytes) {
  const std::string path =
      plex::fuzz::WriteInput("input.frames", reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  try {
    ds::FrameFile f(path);
    const ds::FrameHeader& h = f.header();
    // what opened must describe this file exactly
    if (h.file_bytes != bytes.size() || h.header_bytes > h.file_bytes) __builtin_trap();
    if (h.offsets.size() != f.size() * h.keys.size()) __builtin_trap();
    const bool zstd = h.codec == ds::FrameCodec::kZstd;
    uint64_t frames = 0;
    for (size_t t = 0; t < f.size(); ++t)
      for (size_t k = 0; k < h.keys.size(); ++k) {
        const uint64_t n = static_cast<uint64_t>(h.source.lengths[t]);
        uint64_t bytes = n * h.frame_bytes();
        if (zstd) {
          if (frames + n > h.sizes.size()) __builtin_trap();
          bytes = 0;
          for (uint64_t j = 0; j < n; ++j) bytes += h.sizes[frames + j];
        }
        if (h.offsets[t * h.keys.size() + k] + bytes > h.file_bytes) __builtin_trap();
        frames += n;
      }
    if (frames != h.checksums.size() || (zstd && frames != h.sizes.size())) __builtin_trap();
    // the source check compares with a file beside it: the input itself stands in for it
    try {
      f.CheckSource(path, h.source.names, h.source.lengths);
    } catch (const plex::UserError&) {}
    std::vector<uint8_t> buf;
    uint64_t budget = plex::fuzz::kReadBudget;
    for (size_t t = 0; t < f.size() && budget > 0; ++t)
      for (size_t k = 0; k < h.keys.size(); ++k) {
        const int64_t n = std::min<int64_t>(h.source.lengths[t], static_cast<int64_t>(budget / h.frame_bytes()));
        if (n <= 0) break;
        buf.resize(static_cast<size_t>(n * h.frame_bytes()));
        budget -= buf.size();
        try {
          f.ReadFrames(t, k, 0, n, buf.data());
        } catch (const plex::UserError&) {  // a frame that does not match its checksum
        }
      }
  } catch (const plex::UserError&) {}
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  Try(bytes);
  FixChecksum(&bytes);
  Try(bytes);
  return 0;
}
