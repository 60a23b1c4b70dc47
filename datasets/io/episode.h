// One demonstration in memory, as the HDF5 readers return it and the writers take it. No
// torch. Images are RGB uint8, channels last, row 0 = top of the picture (the authors'
// Meta-World files store BGR: their reader converts).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace plex::datasets {

// [n, dim] row-major doubles (low-dim observations, actions, states).
struct LowDim {
  int64_t dim = 0;
  std::vector<double> data;
  int64_t rows() const { return dim > 0 ? static_cast<int64_t>(data.size()) / dim : 0; }
};

// [n, height, width, 3] uint8 RGB.
struct ImageSeq {
  int64_t height = 0, width = 0;
  std::vector<uint8_t> data;
  int64_t frame_bytes() const { return height * width * 3; }
  int64_t frames() const { return frame_bytes() > 0 ? static_cast<int64_t>(data.size()) / frame_bytes() : 0; }
};

struct Episode {
  std::string name;  // "demo_7" (robomimic) or the trajectory group's name
  int64_t length = 0;
  std::map<std::string, ImageSeq> images;  // obs/<key>, e.g. "corner_image"
  std::map<std::string, LowDim> lowdim;    // obs/<key>, e.g. "proprio"
  // next_obs/<key> (obs shifted by one step; written when non-empty, read only when asked)
  std::map<std::string, ImageSeq> next_images;
  std::map<std::string, LowDim> next_lowdim;
  LowDim actions;                  // [N, A]; dim 0 when absent (video-only data)
  LowDim states;                   // [N, D] flattened simulator state; dim 0 when absent
  std::vector<double> rewards;     // [N] or empty
  std::vector<uint8_t> dones;      // [N] or empty
  std::vector<uint8_t> successes;  // [N] per-step success flags or empty
  std::optional<bool> success;     // episode-level attribute
  std::string model_file;          // MJCF XML, robomimic's attr
  std::string ep_meta;             // JSON string attr, optional
};

}  // namespace plex::datasets
