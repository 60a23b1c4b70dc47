// Robomimic-format HDF5 files (docs/datasets.md): reading files other
// tools wrote, and writing our generated data so Robomimic's own loader accepts it. No torch.
//
//   data                 attrs total (int), env_args (JSON string), anything else kept
//   data/demo_N          attr num_samples (required), model_file / ep_meta / success optional
//     actions [N,A], rewards [N], dones [N], states [N,D], successes [N]   all optional
//     obs/<key>, next_obs/<key>: images uint8 [N,H,W,3], low-dim [N] or [N,D]
//     other groups (e.g. states/...) are listed and skipped
//   mask/<name>          1-D strings: demo names (fixed- or variable-length)
//
// Demos are ordered by their number (demo_2 before demo_10; gaps allowed). Opening a file
// validates it: num_samples against every dataset's first dimension, data.total against the
// sum, mask entries against the demos. Every error is a plex::UserError "FILE: demo_N: key: why".
#pragma once

#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "datasets/io/episode.h"
#include "datasets/io/hdf5.h"

namespace plex::datasets {

struct KeyInfo {
  std::string path;  // relative to the demo: "actions", "obs/agentview_image"
  std::vector<int64_t> shape;
  std::string dtype;    // uint8, float64, bool, ...
  std::string filters;  // "gzip" etc.
  bool chunked = false;
};

struct DemoInfo {
  std::string name;    // demo_N
  int64_t number = 0;  // N
  int64_t num_samples = 0;
  std::vector<KeyInfo> keys;                 // datasets directly under the demo, then obs/, next_obs/
  std::vector<std::string> other_groups;     // nested groups the reader does not use
  std::map<std::string, std::string> attrs;  // printable attribute values
  const KeyInfo* Find(const std::string& path) const;
};

struct RobomimicInfo {
  std::string path;
  bool has_total = false;
  int64_t total = 0;
  std::string env_args;                           // JSON, "" when absent
  std::map<std::string, std::string> data_attrs;  // printable values of every data attr
  std::vector<DemoInfo> demos;                    // numeric order
  std::vector<std::string> other_children;        // entries of data/ that are not demo_N
  std::map<std::string, std::vector<std::string>> masks;
  int64_t SumSamples() const;
};

// What a reader loads from each demo.
struct ReadOptions {
  std::vector<std::string> image_keys;   // obs/<key>: uint8 [N,H,W,3]
  std::vector<std::string> lowdim_keys;  // obs/<key>: numeric [N] or [N,D]
  bool require_actions = true;           // "actions" must exist ([N,A])
  bool read_states = false;              // "states" if present
  bool read_images = true;               // false: check the image keys but load no frames
};

class RobomimicReader {
 public:
  // Opens and validates the file (errors name the file, demo and key).
  explicit RobomimicReader(const std::string& path);

  const RobomimicInfo& info() const { return info_; }
  size_t size() const { return info_.demos.size(); }

  // Demo `i` (numeric order) with the keys `o` asks for, checked for dtype and shape.
  Episode Read(size_t i, const ReadOptions& o) const;
  // Frames [start, start + count) of obs/<key> of demo `i` into `out` (count*H*W*3 bytes): a
  // hyperslab read, for stores that keep frames on disk.
  void ReadFrames(size_t i, const std::string& key, int64_t start, int64_t count, uint8_t* out) const;
  // Demo indices of a mask (mask/<name>); an unknown name lists the available ones.
  std::vector<size_t> MaskIndices(const std::string& name) const;
  // Every demo checked, not just the first: the same keys, dtypes and per-step shapes as the
  // first demo, and finite numbers in every non-image dataset. One line per problem found.
  std::vector<std::string> CheckAllDemos() const;
  // Demo index by name, -1 if absent.
  int64_t IndexOf(const std::string& demo) const;

 private:
  std::string Where(size_t i) const;
  std::string path_;
  h5::Handle file_;
  RobomimicInfo info_;
};

// Human-readable summary for `plex data inspect`: demos, lengths, keys with shapes and dtypes,
// masks, env_args.
std::string FormatInspect(const RobomimicInfo& info, bool all_demos = false);

struct WriterOptions {
  std::string env_args;                           // JSON: {"env_name", "env_version", "type", "env_kwargs"}
  int gzip = 4;                                   // 0 = uncompressed
  int64_t chunk_rows = 8;                         // image rows (frames) per chunk: a window decompresses ~K + 8 frames
  std::map<std::string, std::string> data_attrs;  // extra string attrs on data/
};

// Writes a Robomimic file under a temporary name (PATH.tmp-PID) and renames it to PATH in
// Finish(); a writer destroyed before Finish() removes its temporary file, so a half-written
// file is never left under the final name. Add() is thread-safe: it compresses the episode's
// chunks on the calling thread (h5::EncodeDataset) and locks only to write them.
class RobomimicWriter {
 public:
  RobomimicWriter(std::string path, WriterOptions options);
  ~RobomimicWriter();
  RobomimicWriter(const RobomimicWriter&) = delete;
  RobomimicWriter& operator=(const RobomimicWriter&) = delete;

  // episode.name must be demo_N, unique; every per-step array must have episode.length rows.
  void Add(const Episode& episode);
  // Writes data.total and the masks (e.g. {"train": [...], "valid": [...]}) and renames.
  void Finish(const std::map<std::string, std::vector<std::string>>& masks);

  const std::string& temp_path() const { return tmp_; }
  static std::string TempPrefix(const std::string& path) { return path + ".tmp-"; }

 private:
  std::string path_, tmp_;
  WriterOptions options_;
  h5::Handle file_, data_;
  std::mutex mu_;
  int64_t total_ = 0;
  std::vector<std::string> names_;
  bool finished_ = false;
};

// A fixed-seed train/validation split of demo names: `valid_fraction` of them (rounded, at
// least one when there are two or more and the fraction is > 0) go to "valid".
std::map<std::string, std::vector<std::string>> SplitMasks(const std::vector<std::string>& names, double valid_fraction,
                                                           uint64_t seed);

// Demo number of "demo_N", or -1.
int64_t DemoNumber(const std::string& name);

}  // namespace plex::datasets
