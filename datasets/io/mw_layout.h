// The HDF5 layout the PLEX authors' code wrote for Meta-World, read as it is:
//
//   /                     attr metadata (JSON string, optional)
//   /<trajectory>         one group per trajectory (any name; ordered by the number at the end
//                         of the name, then by name), optional attr metadata
//     observations        uint8 [T,H,W,3] images, stored BGR (converted to RGB on read)
//     proprio_states      [T,P] (8-D: hand xyz + gripper at t and t-1)
//     actions             [T,A]
//     rewards             [T]
//     terminals           [T] done flags
//     full_states|states  [T,D] optional (39-D Meta-World state)
//     successes           [T] optional (or infos/success)
//     infos/goal          [T,3] optional goal position
//
// Episode keys: images["observations"], lowdim["proprio_states"], lowdim["goal"] (from
// infos/goal), actions, rewards, dones (terminals), successes, states.
#pragma once

#include <string>
#include <vector>

#include "datasets/io/episode.h"
#include "datasets/io/hdf5.h"

namespace plex::datasets {

class MwLayoutReader {
 public:
  explicit MwLayoutReader(const std::string& path);  // validates every trajectory's shapes

  size_t size() const { return names_.size(); }
  const std::vector<std::string>& names() const { return names_; }
  int64_t length(size_t i) const { return lengths_.at(i); }
  const std::string& metadata() const { return metadata_; }
  int64_t height() const { return height_; }
  int64_t width() const { return width_; }

  Episode Read(size_t i, bool read_images) const;
  // RGB frames [start, start + count) of trajectory i.
  void ReadFrames(size_t i, int64_t start, int64_t count, uint8_t* out) const;

  std::string Inspect() const;

 private:
  std::string path_;
  h5::Handle file_;
  std::vector<std::string> names_;
  std::vector<int64_t> lengths_;
  std::string metadata_;
  int64_t height_ = 0, width_ = 0;
};

// True when the file looks like the authors' layout (root groups holding `observations`) rather
// than Robomimic's (a `data` group).
bool IsMwLayout(const std::string& path);

}  // namespace plex::datasets
