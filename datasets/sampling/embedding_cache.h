// Embedding cache for planner training. With the image encoder frozen (PL pretraining), every
// frame's encoder features are computed once, in eval mode (centre crop), stored on disk keyed
// by a hash of the encoder (its config and every parameter and buffer) and of the dataset's
// identity (files, sizes, mtimes, demos, keys), and read back instead of images.
//
// What is cached: ObsEncoder output per frame, [F] floats (F = 64 per camera, cameras
// concatenated in the encoder's camera order), i.e. the input of PLEX's image_combiner; plus
// the features of an all-zero image for blank goals. A sampler using tables puts them in
//   batch.obs["features"]  [B,T,F] float32 (zeros on padded steps)
//   batch.goal["features"] [B,F]   float32
// and no images: the model must take these as the encoder's output (see docs/datasets.md).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "datasets/sampling/store.h"
#include "plex/models/image_encoder.h"

namespace plex::datasets {

struct EmbeddingTable {
  int64_t dim = 0;
  std::vector<std::vector<float>> traj;  // per trajectory [N * dim]
  std::vector<float> blank;              // features of an all-zero frame [dim]
  std::string key;                       // cache key (hex)
  std::string path;                      // the cache file
};

// Hex digest of the encoder: its config and the bytes of every parameter and buffer.
std::string EncoderFingerprint(const models::ObsEncoder& encoder);

// Features of every frame of `store` under `encoder`: loaded from `cache_dir` when a file with
// the same key exists, computed (batch_frames frames per forward) and saved otherwise.
// `*built` (optional) says which happened.
std::shared_ptr<const EmbeddingTable> LoadOrBuildEmbeddings(const models::ObsEncoder& encoder,
                                                            const TrajectoryStore& store, const std::string& cache_dir,
                                                            int batch_frames = 64, bool* built = nullptr);

}  // namespace plex::datasets
