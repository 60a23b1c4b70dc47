#include "plex/models/onednn_linear.h"

#include <gtest/gtest.h>

namespace plex::models {
namespace {

// Above the size threshold (oneDNN's path where MKL-DNN is built in) and below it, with and
// without a bias: the product and every gradient equal torch's linear to float rounding.
TEST(OnednnLinear, MatchesTorchLinearForwardAndBackward) {
  for (const auto& [rows, with_bias] : {std::pair{64, true}, std::pair{64, false}, std::pair{3, true}}) {
    torch::manual_seed(3);
    auto x = torch::randn({2, rows / 2 + (rows % 2), 256}, torch::requires_grad());  // [2,R,256]
    auto w = torch::randn({384, 256}, torch::requires_grad());
    auto b = with_bias ? torch::randn({384}, torch::requires_grad()) : torch::Tensor();
    auto g = torch::randn({2, x.size(1), 384});
    auto ours = OnednnLinear(x, w, b);
    auto ref = torch::nn::functional::linear(x, w, b);
    const std::string what = "rows " + std::to_string(rows) + " bias " + std::to_string(with_bias);
    ASSERT_EQ(ours.sizes(), ref.sizes()) << what;
    EXPECT_TRUE(torch::allclose(ours, ref, 1e-4, 1e-4)) << what;
    std::vector<torch::Tensor> inputs{x, w};
    if (with_bias) inputs.push_back(b);
    auto d_ours = torch::autograd::grad({ours}, inputs, {g});
    auto d_ref = torch::autograd::grad({ref}, inputs, {g});
    for (size_t i = 0; i < inputs.size(); ++i)
      EXPECT_TRUE(torch::allclose(d_ours[i], d_ref[i], 1e-3, 1e-3)) << what << " gradient " << i;
  }
}

// A frozen weight (FT's executor): only the input's gradient, which must still be torch's; the
// forward keeps no copy of the input for a weight gradient nobody asks for.
TEST(OnednnLinear, AFrozenWeightGivesTheInputGradient) {
  torch::manual_seed(4);
  auto x = torch::randn({2, 40, 256}, torch::requires_grad());
  auto w = torch::randn({384, 256}), b = torch::randn({384});
  auto g = torch::randn({2, 40, 384});
  auto ours = OnednnLinear(x, w, b);
  auto ref = torch::nn::functional::linear(x, w, b);
  EXPECT_TRUE(torch::allclose(ours, ref, 1e-4, 1e-4));
  auto d_ours = torch::autograd::grad({ours}, {x}, {g});
  auto d_ref = torch::autograd::grad({ref}, {x}, {g});
  EXPECT_TRUE(torch::allclose(d_ours[0], d_ref[0], 1e-3, 1e-3));
}

}  // namespace
}  // namespace plex::models
