// Synthetic batches shaped by a model config: for smoke tests, benchmarks and the
// `plex overfit` sanity check (not training data: the pixels and actions are random).
#pragma once

#include "plex/models/batch.h"
#include "plex/models/config.h"

namespace plex::models {

// B windows of the training length (K + L for PLEX, K otherwise, or `steps` when > 0),
// with left padding of 0..B-1 steps in successive rows (capped at half the window),
// actions in (-1, 1) with padded steps at -10 as the reference loader writes them, and
// episode timesteps starting at 3 * row. Deterministic in `seed`.
Batch SyntheticBatch(const ModelConfig& c, int64_t batch, uint64_t seed, int64_t steps = 0);

}  // namespace plex::models
