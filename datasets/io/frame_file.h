// Frame files: a dataset's images beside the HDF5 file they came from (demo.hdf5 ->
// demo.hdf5.frames), so that a lazy store reads a window with ONE pread instead of an HDF5
// hyperslab that decompresses gzip chunks under HDF5's global lock (docs/datasets.md, "Frame
// files"). Frames are stored raw (count*H*W*3 bytes per window) or each compressed on its own
// with zstd (the default: rendered scenes shrink ~7x, so a window out of the page cache costs a
// seventh of the disk's bandwidth, and zstd's decoder runs outside any lock at ~1.8 GB/s a core).
// No torch, no HDF5 in the read path.
//
// Layout (integers little-endian, version 2):
//   [0, 64)             prefix: magic "PLEXFRMS", u32 version, u32 codec (0 raw, 1 zstd),
//                       u64 header_bytes, u64 checksum, u64 file_bytes, zeros
//   [64, header_bytes)  body: u32 H, u32 W, u32 key count, keys (u32 length + bytes: obs/<key>);
//                       the source HDF5 file: u64 size, i64 mtime (ns), u32 trajectory count, then
//                       per trajectory its name (u32 length + bytes) and i64 frame count; per
//                       trajectory and key the u64 byte offset of its frames; zstd only: per
//                       frame, in file order, its u32 compressed size; per frame, in file order,
//                       a u64 checksum of its (decompressed) bytes; zeros up to header_bytes
//                       (4096-aligned)
//   [header_bytes, ..)  frames: per trajectory, per key, its frames contiguous: raw
//                       [count, H, W, 3] uint8 RGB, or one zstd frame per image
// The checksum is FNV-1a 64 of the header with its own 8 bytes read as zeros.
//
// Opening validates the magic, the version, the codec, the header size and checksum, and that
// every offset, count and compressed size lies inside the file as its size says; CheckSource
// then compares the recorded source with the HDF5 file beside it (size, mtime, trajectory names
// and lengths). Every frame read is decompressed into exactly H*W*3 bytes and checked against
// its checksum. Any failure is a plex::UserError naming the file and what is wrong; a stale
// file's message says how to rebuild it.
//
// WriteFrameFile writes under "<file>.frames.tmp-<pid>", fsyncs and renames, so an
// interrupted conversion leaves no .frames file; temporaries of dead processes are removed by
// the next conversion and never opened by a store. Every write is a fault point
// ("frames-write", plex/core/files.h) for the tests that kill a conversion at every write.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace plex::datasets {

// What a frame file was made from: the HDF5 file's size and modification time, and its
// trajectories (demos) in reader order with their lengths.
struct FrameSource {
  uint64_t size = 0;
  int64_t mtime_ns = 0;
  std::vector<std::string> names;
  std::vector<int64_t> lengths;
};

// How frames are stored: raw bytes, or each image as one zstd frame (level kZstdLevel).
enum class FrameCodec : uint32_t { kRaw = 0, kZstd = 1 };
const char* FrameCodecName(FrameCodec c);             // "raw" | "zstd"
FrameCodec ParseFrameCodec(const std::string& name);  // throws UserError naming the valid ones
// zstd's fast level -1: on rendered 84x84 scenes 7.1x smaller, decoded at ~1.8 GB/s a core (levels
// 1 and 3: 7.2x and 7.4x, decoded at ~1.4 GB/s; docs/datasets.md)
inline constexpr int kZstdLevel = -1;

struct FrameHeader {
  int64_t height = 0, width = 0;
  FrameCodec codec = FrameCodec::kRaw;
  std::vector<std::string> keys;    // image keys (robomimic obs/<key>; "observations" for the Meta-World layout)
  FrameSource source;               // lengths are the frame counts per trajectory
  std::vector<uint64_t> offsets;    // [trajectory * keys + key]: byte offset of its first frame
  std::vector<uint32_t> sizes;      // zstd: one compressed size per frame, in file order (raw: empty)
  std::vector<uint64_t> checksums;  // one per frame, in file order, of its decompressed bytes
  uint64_t header_bytes = 0, file_bytes = 0;
  int64_t frame_bytes() const { return height * width * 3; }
};

inline constexpr uint32_t kFrameFileVersion = 2;
inline constexpr size_t kFramePrefixBytes = 64;

// "<hdf5>.frames".
std::string FrameFilePath(const std::string& hdf5);

// The files a dataset path names, as TrajectoryStore::Load lists them: the file itself, or every
// *.hdf5 / *.h5 file of a directory (sorted, unfinished *.tmp-* files skipped).
std::vector<std::string> DatasetFiles(const std::string& path);

// The header as bytes (checksum filled in) and back. Decode checks everything Open does short
// of the source: `file_bytes` is the size of the file the header came from; `where` prefixes
// errors. Decode reads only what `header` holds, so it is safe on any bytes (fuzzed).
std::string EncodeFrameHeader(FrameHeader h);
FrameHeader DecodeFrameHeader(std::string_view header, uint64_t file_bytes, const std::string& where);

// The checksum of one frame's bytes: 64-bit, eight independent lanes (about 10 GB/s on this
// project's machine, where FNV-1a's byte-serial multiply manages under 1), so every read can be
// checked.
uint64_t FrameChecksum(const uint8_t* data, size_t n);

class FrameFile {
 public:
  // Opens and validates `path` (see the top of this file).
  explicit FrameFile(const std::string& path);
  ~FrameFile();
  FrameFile(const FrameFile&) = delete;
  FrameFile& operator=(const FrameFile&) = delete;

  const std::string& path() const { return path_; }
  const FrameHeader& header() const { return h_; }
  size_t size() const { return h_.source.names.size(); }
  // Index of an image key, -1 when the file does not hold it.
  int KeyIndex(const std::string& key) const;

  // Throws when the file was not made from `hdf5` as it is now: its size or mtime differ, or
  // its trajectories (`names`, `lengths`, as the reader lists them) do.
  void CheckSource(const std::string& hdf5, const std::vector<std::string>& names,
                   const std::vector<int64_t>& lengths) const;
  // Frames [start, start + count) of key `key` of trajectory `t`, HWC RGB, into `out`
  // (count*H*W*3 bytes): one pread, then each frame decompressed (zstd) and checked.
  // Thread-safe, no lock (each thread keeps its own decoder and read buffer).
  void ReadFrames(size_t t, size_t key, int64_t start, int64_t count, uint8_t* out) const;
  // Reads and checks every frame (`plex frames --check`).
  void VerifyAll() const;

 private:
  std::string path_;
  int fd_ = -1;
  FrameHeader h_;
  std::vector<int64_t> first_frame_;  // [trajectory * keys + key]: index of its first checksum
  std::vector<uint64_t> frame_at_;    // zstd: byte offset of frame i (file order), and the end
};

// For benchmarks of datasets larger than RAM: when on, every ReadFrames drops the pages it read
// from the page cache (posix_fadvise DONTNEED), so the next read of them goes to the disk.
void SetDropPagesAfterRead(bool on);

struct FrameFileOptions {
  // Image keys to convert; a camera name ("corner") stands for "<name>_image". Empty: every
  // uint8 [N,H,W,3] obs/ key of the first demo (the Meta-World layout: observations).
  std::vector<std::string> keys;
  FrameCodec codec = FrameCodec::kZstd;  // a file stored otherwise is rebuilt
  bool force = false;                    // rebuild even when an up-to-date frame file exists
  bool progress = false;                 // progress lines on stderr
  // Called after each write with its number (1, 2, ...): the interruption tests stop here.
  std::function<void(int64_t)> after_write;
};

struct FrameFileResult {
  std::string path;                      // the .frames file
  bool written = false;                  // false: it was up to date (and force was off)
  int64_t trajectories = 0, frames = 0;  // frames per key, summed over trajectories
  uint64_t bytes = 0;                    // the file's size
  uint64_t raw_bytes = 0;                // its frames' decompressed size
  double seconds = 0;
};

// Converts one HDF5 file (Robomimic or the Meta-World layout) to its frame file; removes the
// temporaries that killed conversions of it left.
FrameFileResult WriteFrameFile(const std::string& hdf5, const FrameFileOptions& options);

// The source identity of `hdf5` as it is now (opens it with its reader).
FrameSource CurrentSource(const std::string& hdf5);

}  // namespace plex::datasets
