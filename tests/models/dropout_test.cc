#include "plex/models/dropout.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace plex::models {
namespace {

torch::Tensor GeneratorState() { return at::detail::getDefaultCPUGenerator().get_state(); }

// The noise and the generator state after it equal torch's own bernoulli_(1 - p).div_(1 - p),
// for sizes below, at and across mt19937's 624-word refills, from a fresh seed and from odd
// positions in the stream (torch::rand's float draws take one word each), for several p.
TEST(Dropout, NoiseAndGeneratorStateEqualTorchBitForBit) {
  const std::vector<std::vector<int64_t>> shapes{{1}, {7}, {311}, {312}, {313}, {624}, {3, 5, 1000}, {2, 4, 61, 61}};
  int64_t checked = 0;
  for (double p : {0.1, 0.2, 0.5, 0.9}) {
    for (int64_t offset : {0, 1, 623, 1250}) {
      for (const auto& shape : shapes) {
        const std::string what = "p " + std::to_string(p) + " offset " + std::to_string(offset) + " shape " +
                                 std::to_string(shape.size()) + "-d, last " + std::to_string(shape.back());
        torch::manual_seed(11);
        if (offset) torch::rand({offset});
        auto ref = torch::empty(shape).bernoulli_(1 - p).div_(1 - p);
        auto ref_next = torch::rand({5});  // what follows in the stream
        auto ref_state = GeneratorState();

        torch::manual_seed(11);
        if (offset) torch::rand({offset});
        auto ours = DropoutNoise(shape, p, torch::TensorOptions().dtype(torch::kFloat));
        auto ours_next = torch::rand({5});
        ASSERT_TRUE(torch::equal(ours, ref)) << what;
        ASSERT_TRUE(torch::equal(ours_next, ref_next)) << what;
        ASSERT_TRUE(torch::equal(GeneratorState(), ref_state)) << what;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 4 * 4 * 8);
}

// Dropout equals torch::dropout in value and gradient, in training and eval, for a
// contiguous input (drawn here) and a transposed one (torch's own path).
TEST(Dropout, EqualsTorchDropoutWithGradients) {
  for (bool contiguous : {true, false}) {
    for (bool train : {true, false}) {
      const std::string what = std::string(contiguous ? "contiguous" : "transposed") + (train ? " train" : " eval");
      const auto src = torch::randn({40, 30});
      auto a = src.clone().requires_grad_(true), b = src.clone().requires_grad_(true);  // leaves
      auto xa = contiguous ? a : a.t(), xb = contiguous ? b : b.t();
      auto g = torch::randn(xa.sizes());
      torch::manual_seed(5);
      auto ref = torch::dropout(xa, 0.3, train);
      torch::manual_seed(5);
      auto ours = Dropout(xb, 0.3, train);
      ASSERT_TRUE(torch::equal(ours, ref)) << what;
      (ref * g).sum().backward();
      (ours * g).sum().backward();
      ASSERT_TRUE(torch::equal(b.grad(), a.grad())) << what;
    }
  }
  auto x = torch::randn({4, 4});
  EXPECT_TRUE(Dropout(x, 0.0, true).is_same(x));
  EXPECT_TRUE(torch::equal(Dropout(x, 1.0, true), torch::zeros_like(x)));
  EXPECT_THROW(DropoutNoise({3}, 1.0, torch::TensorOptions()), c10::Error);
}

}  // namespace
}  // namespace plex::models
