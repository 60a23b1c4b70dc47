#include <gtest/gtest.h>
#include <torch/torch.h>

#include "plex/models/process.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // the process settings every trainer and model test runs under (the libraries make none):
  // 1 thread for deterministic reductions and no oversubscription on 2 cores
  plex::ConfigureProcess(1);
  return RUN_ALL_TESTS();
}
