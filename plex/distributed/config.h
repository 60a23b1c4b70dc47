// How a data-parallel run talks (no torch): the `train.distributed` section of a run config.
// The process count and ranks are not config: they come from the launcher (torchrun's or
// SLURM's variables, or `plex train --nproc N`), so one config resumes at any world size.
#pragma once

#include <string>

#include "plex/core/config.h"

namespace plex::distributed {

struct DistributedConfig {
  // auto: nccl when train.device is CUDA, else gloo. nccl needs a CUDA LibTorch.
  std::string backend = "auto";
  // Seconds a rank waits for the others: joining the group, each collective, and the
  // barriers around rank 0's writes (the embedding cache build too). A rank that dies or never
  // joins ends every process within about this long, with an error naming it.
  double timeout_s = 300;
  // Gradients are all-reduced in flat buckets of at most this many MiB.
  double bucket_mb = 25;

  template <class A>
  void Serialize(A* a) {
    a->Visit("backend", &backend, {"auto", "gloo", "nccl"});
    a->Visit("timeout_s", &timeout_s, Above(0));
    a->Visit("bucket_mb", &bucket_mb, Above(0));
  }
};

}  // namespace plex::distributed
