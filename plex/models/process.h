// A LibTorch program's process-wide settings, made once by its main before it builds models or
// trainers (plex/core/runtime.h says why they are a main's business, never a library's).
// `plex train` and the experiment mains pass train.threads, the benches their --threads, the
// test main 1. Calling it again (a bench looping over thread counts) applies the new count.
#pragma once

#include <torch/torch.h>

#include <algorithm>

#include "plex/core/runtime.h"

namespace plex {

// torch's intra-op threads and OpenBLAS's threads set to `threads` (at least 1), and
// KeepFreedMemory().
inline void ConfigureProcess(int threads) {
  threads = std::max(1, threads);
  KeepFreedMemory();
  SetBlasThreads(threads);
  torch::set_num_threads(threads);
}

}  // namespace plex
