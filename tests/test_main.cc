#include <gtest/gtest.h>
#include <torch/torch.h>

#include "plex/core/runtime.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  torch::set_num_threads(1);  // deterministic reductions and no oversubscription on 2 cores
  plex::SetBlasThreads(1);
  plex::KeepFreedMemory();
  return RUN_ALL_TESTS();
}
