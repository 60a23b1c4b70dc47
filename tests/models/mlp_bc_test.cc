#include "plex/models/mlp_bc.h"

#include <gtest/gtest.h>

#include "plex/core/error.h"
#include "tests/golden.h"
#include "tests/lowdim_baseline.h"
#include "tests/tiny_configs.h"
#include "tests/tune_styles.h"

namespace plex::models {
namespace {

using plex::testing::AllClose;
using torch::indexing::Slice;

ModelConfig SmallConfig() {
  ModelConfig c = plex::testing::LowDimBaselineConfig("mlp_bc");
  c.mlp_hidden = {32, 32};
  return c;
}

Batch RandomBatch(int64_t B, int64_t T) { return plex::testing::RandomLowDimBatch(B, T); }

TEST(MlpBc, ShapesAndParameterNames) {
  torch::manual_seed(0);
  MlpBc bc(SmallConfig());
  auto names = bc->named_parameters().keys();
  // lowdim identity: the observation encoder has no parameters
  EXPECT_EQ(names, (std::vector<std::string>{"mlp.0.weight", "mlp.0.bias", "mlp.2.weight", "mlp.2.bias",
                                             "action_head.out.weight", "action_head.out.bias"}));
  EXPECT_EQ(bc->named_parameters()["mlp.0.weight"].size(1), 5 + 3);  // obs + raw proprio
  EXPECT_TRUE(bc->ReferenceNames().empty());
  auto out = bc->Forward(RandomBatch(2, 4), LossWeights{});
  EXPECT_EQ(out.outputs.at("actions").sizes(), torch::IntArrayRef({2, 4, 2}));
  EXPECT_EQ(out.losses.at("action").dim(), 0);
  // masked proprio is left out of the input
  auto c = SmallConfig();
  c.masked = {"proprio"};
  MlpBc no_prop(c);
  EXPECT_EQ(no_prop->named_parameters()["mlp.0.weight"].size(1), 5);
}

TEST(MlpBc, OverfitsATinyBatch) {
  torch::manual_seed(1);
  MlpBc bc(SmallConfig());
  Batch b = RandomBatch(4, 3);
  torch::optim::Adam opt(bc->parameters(), torch::optim::AdamOptions(3e-3));
  const double first = bc->Forward(b, LossWeights{}).losses.at("total").item<double>();
  double last = first;
  for (int step = 0; step < 300 && last > 0.1 * first; ++step) {
    opt.zero_grad();
    auto loss = bc->Forward(b, LossWeights{}).losses.at("total");
    loss.backward();
    opt.step();
    last = loss.item<double>();
  }
  EXPECT_LT(last, 0.1 * first) << "first " << first << " last " << last;
}

TEST(MlpBc, PaddedStepsDoNotContributeToTheLoss) {
  torch::manual_seed(2);
  MlpBc bc(SmallConfig());
  Batch b = RandomBatch(2, 4);
  b.mask.index_put_({0, Slice(0, 2)}, 0.0);
  b.mask.index_put_({1, 0}, 0.0);
  auto loss = bc->Forward(b, LossWeights{}).losses.at("action");
  Batch b2 = b;
  b2.actions = b.actions.clone();
  b2.actions.index_put_({0, Slice(0, 2)}, -10.0);  // the training loader's padding value
  b2.actions.index_put_({1, 0}, 5.0);
  EXPECT_EQ(bc->Forward(b2, LossWeights{}).losses.at("action").item<float>(), loss.item<float>());
  // a real step's target does count
  b2.actions.index_put_({1, 3}, 0.9);
  EXPECT_NE(bc->Forward(b2, LossWeights{}).losses.at("action").item<float>(), loss.item<float>());
}

TEST(MlpBc, ActUsesTheLastStep) {
  torch::manual_seed(3);
  MlpBc bc(SmallConfig());
  bc->eval();
  torch::NoGradGuard ng;
  Batch b = RandomBatch(2, 5);
  auto a = bc->Act(b);
  ASSERT_EQ(a.sizes(), torch::IntArrayRef({2, 2}));
  EXPECT_TRUE(AllClose(a, bc->Forward(b, LossWeights{}).outputs.at("actions").select(1, 4), 1e-6));
}

TEST(MlpBc, ApplyTuneStyles) {
  torch::manual_seed(4);
  auto c = SmallConfig();
  c.action_head.hidden_layers = 1;
  MlpBc bc(c);
  plex::testing::ExpectExecutorTuneStyles(*bc, {"mlp.0.weight"}, {"mlp.2.weight"});
}

TEST(MlpBc, GaussianHeadOnTopOfTheMlp) {
  torch::manual_seed(5);
  auto c = SmallConfig();
  c.action_head.kind = "gaussian";
  MlpBc bc(c);
  EXPECT_EQ(bc->named_parameters()["action_head.out.weight"].sizes(), torch::IntArrayRef({4, 32}));
  auto out = bc->Forward(RandomBatch(2, 3), LossWeights{});
  EXPECT_EQ(out.outputs.at("actions").sizes(), torch::IntArrayRef({2, 3, 2}));
  EXPECT_TRUE(torch::isfinite(out.losses.at("total")).item<bool>());
}

TEST(MlpBc, ImageObservations) {
  torch::manual_seed(6);
  auto c = SmallConfig();
  plex::testing::UseTinyImages(&c.obs, {"corner"});
  MlpBc bc(c);
  EXPECT_EQ(bc->named_parameters()["mlp.0.weight"].size(1), 8 + 3);
  Batch b = RandomBatch(2, 3);
  b.obs.clear();
  b.obs["corner"] = torch::randint(0, 256, {2, 3, 3, 16, 16}, torch::kUInt8);
  auto out = bc->Forward(b, LossWeights{});
  EXPECT_EQ(out.outputs.at("actions").sizes(), torch::IntArrayRef({2, 3, 2}));
  out.losses.at("total").backward();
  EXPECT_TRUE(bc->obs_encoder->camera("corner")->fc->weight.grad().defined());
  TuneConfig t;
  t.image_encoder = "none";
  bc->ApplyTune(t);
  for (const auto& p : bc->obs_encoder->parameters()) EXPECT_FALSE(p.requires_grad());
  EXPECT_TRUE(bc->named_parameters()["mlp.0.weight"].requires_grad());
  bc->eval();
  EXPECT_EQ(bc->Act(b).sizes(), torch::IntArrayRef({2, 2}));
}

}  // namespace
}  // namespace plex::models
