#include <gtest/gtest.h>
#include <torch/torch.h>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  torch::set_num_threads(1);  // deterministic reductions and no oversubscription on 2 cores
  return RUN_ALL_TESTS();
}
