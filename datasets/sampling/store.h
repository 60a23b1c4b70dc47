// Trajectories ready for window sampling. Frames are kept once, as uint8 HWC in one buffer per
// trajectory and camera (memory close to the raw size: windows never copy frames until a batch
// is assembled), or left on disk (lazy) and read per window: by one pread from the file's frame
// file (<file>.frames, datasets/io/frame_file.h) when it has one, else by an HDF5 hyperslab.
// Low-dim data is float32. No torch.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "datasets/io/episode.h"
#include "datasets/sampling/config.h"

namespace plex::datasets {

class RobomimicReader;
class MwLayoutReader;
class FrameFile;

struct StoredTrajectory {
  std::string task;
  std::string source;  // file
  std::string name;    // demo / trajectory group
  int64_t length = 0;
  std::vector<std::vector<uint8_t>> frames;     // per camera [N,H,W,3]; empty when lazy
  std::vector<float> proprio;                   // [N,P]; empty when the dataset has none
  std::vector<float> actions;                   // [N,A]; empty for video-only data
  std::vector<double> rewards;                  // [N]; empty without rewards (the sampler makes returns-to-go)
  std::vector<int64_t> success_steps;           // steps whose success flag is set, ascending
  bool has_success_flags = false;               // the data has per-step success flags
  bool file_train = false, file_valid = false;  // robomimic mask/train, mask/valid membership
  int reader = -1;                              // lazy: which open file
  size_t reader_index = 0;                      //   and which demo in it
};

class TrajectoryStore {
 public:
  // Loads a file or every *.hdf5 / *.h5 file of a directory (sorted by name).
  static std::shared_ptr<TrajectoryStore> Load(const DatasetConfig& config);
  // From episodes in memory (tests, converters): images[image_keys[c]], lowdim[proprio_keys...].
  static std::shared_ptr<TrajectoryStore> FromEpisodes(const std::vector<Episode>& episodes,
                                                       const DatasetConfig& config, const std::string& task);
  ~TrajectoryStore();

  size_t size() const { return trajs_.size(); }
  const StoredTrajectory& traj(size_t i) const { return trajs_.at(i); }
  const std::vector<std::string>& cameras() const { return cameras_; }
  int64_t height() const { return height_; }
  int64_t width() const { return width_; }
  int64_t proprio_dim() const { return proprio_dim_; }  // 0 when absent
  int64_t action_dim() const { return action_dim_; }    // 0 when absent
  int64_t total_frames() const { return total_frames_; }
  bool lazy() const { return config_.lazy; }
  const DatasetConfig& config() const { return config_; }

  // Frames [start, start + count) of camera `cam` of trajectory `t`, HWC RGB, into `out`.
  void CopyFrames(size_t t, size_t cam, int64_t start, int64_t count, uint8_t* out) const;
  // Pointer to frame `step` when frames are in memory, nullptr when lazy.
  const uint8_t* Frame(size_t t, size_t cam, int64_t step) const;

  // Bytes held in RAM by frames and low-dim arrays.
  int64_t ResidentBytes() const;
  // Stable identity of the content: files (name, size, mtime), demos, lengths, keys. Used to
  // key the embedding cache.
  std::string Identity() const;

 private:
  TrajectoryStore() = default;
  void AddEpisode(Episode&& e, const std::string& task, const std::string& source, int reader, size_t index);
  void LoadFile(const std::string& path);

  DatasetConfig config_;
  std::vector<std::string> cameras_;
  int64_t height_ = 0, width_ = 0, proprio_dim_ = -1, action_dim_ = -1, total_frames_ = 0;
  std::vector<StoredTrajectory> trajs_;
  std::vector<std::unique_ptr<RobomimicReader>> rm_;
  std::vector<std::unique_ptr<MwLayoutReader>> mw_;
  std::vector<int> reader_kind_;  // per reader: 0 robomimic (index into rm_), 1 mw
  std::vector<size_t> reader_slot_;
  std::vector<std::unique_ptr<FrameFile>> frame_files_;  // lazy: per reader, its frame file or null
  std::string identity_;
};

}  // namespace plex::datasets
