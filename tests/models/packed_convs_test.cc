#include "plex/models/packed_convs.h"

#include <gtest/gtest.h>

#include "plex/models/image_encoder.h"

namespace plex::models {
namespace {

// Restores the process-wide switch however the test ends.
struct PackedSwitch {
  explicit PackedSwitch(bool on) { SetPackedInference(on); }
  ~PackedSwitch() { SetPackedInference(true); }
};

// The module path's output for x (the packed path switched off).
template <typename Trunk>
torch::Tensor ModulePath(Trunk& trunk, const torch::Tensor& x) {
  PackedSwitch off(false);
  return trunk->forward(x);
}

// Non-trivial BatchNorm statistics and affine terms, so a wrong fold shows.
void RandomiseBatchNorms(torch::nn::Module& m) {
  torch::NoGradGuard no_grad;
  for (const auto& sub : m.modules())
    if (auto* bn = sub->as<torch::nn::BatchNorm2dImpl>()) {
      bn->running_mean.uniform_(-0.5, 0.5);
      bn->running_var.uniform_(0.5, 2.0);
      bn->weight.uniform_(0.5, 1.5);
      bn->bias.uniform_(-0.2, 0.2);
    }
}

void ExpectClose(const torch::Tensor& a, const torch::Tensor& b, const std::string& what) {
  ASSERT_EQ(a.sizes(), b.sizes()) << what;
  const double scale = b.abs().max().item<double>();
  EXPECT_LT((a - b).abs().max().item<double>(), 1e-4 * scale + 1e-5) << what;
}

TEST(PackedConvs, ResNet18EvalMatchesTheModulesAndFollowsWeightChanges) {
  if (!at::hasMKLDNN()) GTEST_SKIP() << "LibTorch built without oneDNN";
  torch::manual_seed(0);
  ResNet18Trunk trunk;
  RandomiseBatchNorms(*trunk);
  trunk->eval();
  torch::NoGradGuard no_grad;
  for (int64_t n : {1, 5}) {
    auto x = torch::rand({n, 3, 76, 76});
    ASSERT_TRUE(trunk->Packed(x));
    ExpectClose(trunk->forward(x), ModulePath(trunk, x), "batch " + std::to_string(n));
  }
  // an in-place change (an optimiser step, load_state_dict) is seen on the next forward
  auto x = torch::rand({2, 3, 76, 76});
  auto before = trunk->forward(x);
  trunk->layer3[0]->as<BasicBlockImpl>()->bn2->running_var.mul_(4.0);
  trunk->conv1->weight.mul_(-1.0);
  auto after = trunk->forward(x);
  EXPECT_GT((after - before).abs().max().item<double>(), 1e-3);
  ExpectClose(after, ModulePath(trunk, x), "after in-place changes");
  // so is a replaced tensor
  trunk->layer4[1]->as<BasicBlockImpl>()->conv2->weight.set_data(torch::randn({512, 512, 3, 3}) * 0.01);
  ExpectClose(trunk->forward(x), ModulePath(trunk, x), "after set_data");
}

TEST(PackedConvs, LightTrunkMatchesTheModules) {
  if (!at::hasMKLDNN()) GTEST_SKIP() << "LibTorch built without oneDNN";
  torch::manual_seed(1);
  LightTrunk trunk(16);
  torch::NoGradGuard no_grad;
  auto x = torch::rand({3, 3, 76, 76});
  ExpectClose(trunk->forward(x), ModulePath(trunk, x), "light trunk");
}

// Whenever a gradient or batch statistics are wanted, the modules run: training-mode
// BatchNorm, trainable weights under grad mode, a non-float input.
TEST(PackedConvs, NotUsedWhenGradientsOrBatchStatisticsAreWanted) {
  torch::manual_seed(2);
  ResNet18Trunk trunk;
  auto x = torch::rand({2, 3, 76, 76});
  trunk->train();
  EXPECT_FALSE(trunk->Packed(x));  // batch statistics
  trunk->eval();
  EXPECT_FALSE(trunk->Packed(x));  // trainable weights, grad mode on
  auto y = trunk->forward(x);
  ASSERT_TRUE(y.requires_grad());
  y.sum().backward();
  EXPECT_TRUE(trunk->conv1->weight.grad().defined());
  EXPECT_FALSE(trunk->Packed(x.to(torch::kDouble)));
  for (auto& p : trunk->parameters()) p.set_requires_grad(false);  // frozen, as in PL: packed
  EXPECT_EQ(trunk->Packed(x), at::hasMKLDNN());
  EXPECT_FALSE(trunk->Packed(x.clone().requires_grad_()));  // a gradient for the input is wanted
  PackedSwitch off(false);
  EXPECT_FALSE(trunk->Packed(x));
}

}  // namespace
}  // namespace plex::models
