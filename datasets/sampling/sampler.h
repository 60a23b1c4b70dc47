// Training windows for every PLEX stage, as plex::models::Batch tensors
// (docs/datasets.md, "Sampling").
//
// A window holds T = K + L consecutive frames ending at a step drawn uniformly from the
// trajectory; trajectories are drawn in proportion to their length, datasets by mixture
// weight. Steps before the start are left padding: zero images / proprio / actions, mask 0,
// timestep 0; real steps carry their absolute episode timestep.
//
// Goal image styles (goal_style), from another trajectory of the same task (goal_source:
// other; falls back to the same one when the task has a single trajectory in the split) or
// the window's own trajectory (same: what the authors' sampler does for video-only data; the
// paper does not say):
//   first-success   the first frame whose success flag is set (the last frame if none)
//   random-success  a uniformly drawn success frame (the last frame if none)
//   random-next     a frame among the N after the window's end (same trajectory; clamped)
//   random-last     a frame among the trajectory's last N
//   blank           zeros
// Modalities per dataset: video (images + goal; no proprio/actions), visuomotor (images,
// proprio, actions; blank goal: play data has no task), full (everything). In a mixed batch
// the per-sample flags has_actions / has_proprio / has_goal say what is real.
//
// Returns-to-go (FillReturns(), for models with condition_on_returns): Batch::returns
// [B,T,1] = the trajectory's return-to-go at step t under (reward_type, return_discount)
// (datasets/io/returns.h: by default the undiscounted sum of its rewards from t to its end, the
// Decision Transformer's convention), divided by return_scale; padding steps hold 0. The
// absorbing tail's bounds are taken over every trajectory of every dataset.
//
// Determinism: batch i of a split is drawn from a generator seeded by (seed, split, i), so
// BatchLoader gives the same batches whatever its thread count.
#pragma once

#include <torch/torch.h>

#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "datasets/sampling/config.h"
#include "datasets/sampling/store.h"
#include "plex/models/batch.h"

namespace plex::datasets {

struct EmbeddingTable;

enum class Split { kTrain, kValid };

// Batch.obs / Batch.goal key of cached per-frame encoder features (see embedding_cache.h):
// obs["features"] [B,T,F] float32, goal["features"] [B,F]; PLEX consumes them in place of images.
using models::kFeaturesKey;

struct WindowRef {
  int dataset = 0;
  int traj = 0;
  int64_t end = 0;     // last step of the window (inclusive)
  int goal_traj = -1;  // -1: blank goal
  int64_t goal_step = -1;
};

// One process's part of every batch in data-parallel training: rows
// [rank * B / count, (rank + 1) * B / count) of the batch drawn for (seed, split, i), so the
// processes together see exactly the one-process batch (B = data.batch_size, a multiple of
// count).
struct Shard {
  int rank = 0;
  int count = 1;
};

struct SampledBatch {
  models::Batch batch;
  torch::Tensor has_actions;  // [B] float, 1 where actions are real (not video-only data)
  torch::Tensor has_proprio;  // [B] float
  torch::Tensor has_goal;     // [B] float, 0 for blank goals
  torch::Tensor dataset;      // [B] int64 dataset index
  std::vector<WindowRef> windows;
};

class WindowSampler {
 public:
  // All stores must share cameras and image size; proprio / action sizes must agree where
  // present.
  WindowSampler(SamplerConfig config, std::vector<std::shared_ptr<const TrajectoryStore>> stores);
  // Loads every dataset of the config.
  static std::shared_ptr<WindowSampler> FromConfig(const SamplerConfig& config);

  std::vector<WindowRef> Draw(Split split, uint64_t batch_index) const;
  SampledBatch Assemble(const std::vector<WindowRef>& windows) const;
  SampledBatch Sample(Split split, uint64_t batch_index, Shard shard = {}) const;

  // Fill Batch::returns from now on; every trajectory must have what the convention reads
  // (rewards; success flags for sparse or a discount < 1: UserError naming the dataset and
  // trajectory otherwise). Call before batches are drawn.
  void FillReturns();
  // Trajectory `traj` of dataset `dataset`: its returns-to-go [N], in reward units (before
  // return_scale); empty before FillReturns.
  const std::vector<double>& ReturnsToGo(int dataset, int traj) const;

  // Planner batches from cached features instead of images (one table per dataset, in order).
  void UseEmbeddings(std::vector<std::shared_ptr<const EmbeddingTable>> tables);
  bool uses_embeddings() const { return !tables_.empty(); }

  const SamplerConfig& config() const { return config_; }
  const std::vector<std::shared_ptr<const TrajectoryStore>>& stores() const { return stores_; }
  // Trajectory indices of a dataset in a split (after caps).
  const std::vector<int>& Indices(Split split, int dataset) const;
  int64_t proprio_dim() const { return proprio_dim_; }
  int64_t action_dim() const { return action_dim_; }

 private:
  struct Pool {  // one dataset's trajectories in one split
    std::vector<int> trajs;
    std::vector<int64_t> cum;  // cumulative lengths, for length-proportional draws
    std::map<std::string, std::vector<int>> by_task;
  };
  void BuildPools();

  SamplerConfig config_;
  std::vector<std::shared_ptr<const TrajectoryStore>> stores_;
  std::vector<Pool> train_, valid_;
  std::vector<std::shared_ptr<const EmbeddingTable>> tables_;
  int64_t proprio_dim_ = 0, action_dim_ = 0, H_ = 0, W_ = 0;
  bool fill_returns_ = false;
  std::vector<std::vector<std::vector<double>>> returns_;  // [dataset][traj][step], by FillReturns
  std::vector<std::string> cameras_;
};

// Assembles batches on background threads, `prefetch` ahead, delivered in batch-index order.
// With threads = 0, Next() assembles on the caller.
class BatchLoader {
 public:
  BatchLoader(std::shared_ptr<const WindowSampler> sampler, Split split, int threads, int prefetch,
              uint64_t first_batch = 0, Shard shard = {});
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  SampledBatch Next();

 private:
  void Work();

  std::shared_ptr<const WindowSampler> sampler_;
  Split split_;
  Shard shard_;
  int prefetch_;
  uint64_t next_out_, next_job_;
  std::map<uint64_t, SampledBatch> ready_;
  std::string error_;
  bool stop_ = false;
  std::mutex mu_;
  std::condition_variable cv_work_, cv_ready_;
  std::vector<std::thread> threads_;
};

}  // namespace plex::datasets
