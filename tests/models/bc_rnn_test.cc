#include "plex/models/bc_rnn.h"

#include <gtest/gtest.h>

#include "plex/core/error.h"
#include "plex/models/registry.h"
#include "tests/golden.h"
#include "tests/lowdim_baseline.h"
#include "tests/tiny_configs.h"
#include "tests/tune_styles.h"

namespace plex::models {
namespace {

using plex::testing::AllClose;
using torch::indexing::Slice;

ModelConfig SmallConfig() {
  ModelConfig c = plex::testing::LowDimBaselineConfig("bc_rnn");
  c.planner.context = 4;
  plex::testing::UseTinyRnn(&c);  // 2 x 8, horizon 4
  return c;
}

Batch RandomBatch(int64_t B, int64_t T) { return plex::testing::RandomLowDimBatch(B, T); }

// Steps [from, to) of every time-indexed tensor of `b`.
Batch Steps(const Batch& b, int64_t from, int64_t to) {
  Batch out;
  for (const auto& [k, v] : b.obs) out.obs[k] = v.index({Slice(), Slice(from, to)});
  out.proprio = b.proprio.index({Slice(), Slice(from, to)});
  out.actions = b.actions.index({Slice(), Slice(from, to)});
  out.mask = b.mask.index({Slice(), Slice(from, to)});
  return out;
}

double Loss(BcRnnImpl& m, const Batch& b) { return m.Forward(b, LossWeights{}).losses.at("action").item<double>(); }

TEST(BcRnn, ShapesAndParameterNames) {
  torch::manual_seed(0);
  BcRnn m(SmallConfig());
  auto names = m->named_parameters().keys();
  // lowdim identity: the observation encoder has no parameters; PyTorch's LSTM names
  EXPECT_EQ(names, (std::vector<std::string>{"rnn.weight_ih_l0", "rnn.weight_hh_l0", "rnn.bias_ih_l0", "rnn.bias_hh_l0",
                                             "rnn.weight_ih_l1", "rnn.weight_hh_l1", "rnn.bias_ih_l1", "rnn.bias_hh_l1",
                                             "action_head.out.weight", "action_head.out.bias"}));
  EXPECT_EQ(m->named_parameters()["rnn.weight_ih_l0"].sizes(), torch::IntArrayRef({4 * 8, 5 + 3}));  // obs + proprio
  EXPECT_EQ(m->named_parameters()["action_head.out.weight"].sizes(), torch::IntArrayRef({2, 8}));
  EXPECT_TRUE(m->ReferenceNames().empty());
  auto out = m->Forward(RandomBatch(2, 4), LossWeights{});
  EXPECT_EQ(out.outputs.at("actions").sizes(), torch::IntArrayRef({2, 4, 2}));
  EXPECT_EQ(out.losses.at("action").dim(), 0);
  EXPECT_NEAR(out.losses.at("total").item<double>(), out.losses.at("action").item<double>(), 1e-7);
  LossWeights none;
  none.action = 0;
  EXPECT_FALSE(m->Forward(RandomBatch(2, 4), none).losses.count("action"));
  // masked proprio is left out of the input
  auto c = SmallConfig();
  c.masked = {"proprio"};
  BcRnn no_prop(c);
  EXPECT_EQ(no_prop->named_parameters()["rnn.weight_ih_l0"].size(1), 5);
}

TEST(BcRnn, ConfigErrorsNameTheKey) {
  auto expect_key = [](ModelConfig c, const std::string& key) {
    try {
      MakePolicy(c);
      FAIL() << "accepted, expected an error on " << key;
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find("key 'model." + key + "'"), std::string::npos) << e.what();
    }
  };
  auto c = SmallConfig();
  c.planner.context = 10;  // != rnn.horizon 4
  expect_key(c, "planner.context");
  c = SmallConfig();
  c.rnn.layers = 0;
  expect_key(c, "rnn.layers");
  c = SmallConfig();
  c.rnn.hidden = 0;
  expect_key(c, "rnn.hidden");
}

TEST(BcRnn, OverfitsATinyBatch) {
  torch::manual_seed(1);
  BcRnn m(SmallConfig());
  Batch b = RandomBatch(4, 4);
  b.mask.index_put_({0, Slice(0, 2)}, 0.0);  // with padding, as the sampler delivers episode starts
  torch::optim::Adam opt(m->parameters(), torch::optim::AdamOptions(1e-2));
  const double first = Loss(*m, b);
  double last = first;
  for (int step = 0; step < 400 && last > 0.1 * first; ++step) {
    opt.zero_grad();
    auto loss = m->Forward(b, LossWeights{}).losses.at("total");
    loss.backward();
    opt.step();
    last = loss.item<double>();
  }
  EXPECT_LT(last, 0.1 * first) << "first " << first << " last " << last;
}

TEST(BcRnn, GmmHeadNllFallsAndActionsStayInRange) {
  torch::manual_seed(2);
  auto c = SmallConfig();
  c.action_head.kind = "gmm";  // Robomimic's head: 5 modes, tanh means, softplus + 1e-4 scales
  BcRnn m(c);
  EXPECT_EQ(m->named_parameters()["action_head.out.weight"].sizes(), torch::IntArrayRef({5 * (2 * 2 + 1), 8}));
  Batch b = RandomBatch(3, 4);
  torch::optim::Adam opt(m->parameters(), torch::optim::AdamOptions(1e-2));
  const double first = Loss(*m, b);
  double last = first;
  for (int step = 0; step < 100; ++step) {
    opt.zero_grad();
    auto loss = m->Forward(b, LossWeights{}).losses.at("total");
    loss.backward();
    opt.step();
    last = loss.item<double>();
  }
  ASSERT_TRUE(std::isfinite(last));
  EXPECT_LT(last, first - 0.5) << "NLL per action dim: first " << first << " last " << last;
  m->eval();
  torch::NoGradGuard ng;
  auto a = m->Act(b);
  ASSERT_EQ(a.sizes(), torch::IntArrayRef({3, 2}));
  EXPECT_LE(a.abs().max().item<double>(), 1.0);
  // deployment executes the most likely mode's mean: Forward's actions at the last step
  EXPECT_TRUE(AllClose(a, m->Forward(b, LossWeights{}).outputs.at("actions").select(1, 3), 1e-6));
}

TEST(BcRnn, PaddedStepsDoNotChangeTheLoss) {
  torch::manual_seed(3);
  BcRnn m(SmallConfig());
  Batch b = RandomBatch(2, 4);
  b.mask.index_put_({0, Slice(0, 2)}, 0.0);
  b.mask.index_put_({1, 0}, 0.0);
  const double loss = Loss(*m, b);
  // padded steps' targets, observations and proprio do not reach the loss (nor the LSTM state)
  Batch b2 = b;
  b2.actions = b.actions.clone();
  b2.obs["state"] = b.obs.at("state").clone();
  b2.proprio = b.proprio.clone();
  b2.actions.index_put_({0, Slice(0, 2)}, -10.0);  // the training loader's padding value
  b2.actions.index_put_({1, 0}, 5.0);
  b2.obs["state"].index_put_({0, Slice(0, 2)}, 7.0);
  b2.obs["state"].index_put_({1, 0}, -3.0);
  b2.proprio.index_put_({1, 0}, 4.0);
  EXPECT_NEAR(Loss(*m, b2), loss, 1e-6);
  // a padded window gives exactly the unpadded window of its real steps: the LSTM starts
  // from the zero state at the first real step
  auto padded = m->Forward(b, LossWeights{}).outputs.at("actions");  // [2,4,2]
  Batch real0 = Steps(b, 2, 4);
  real0.obs["state"] = real0.obs["state"].index({Slice(0, 1)});
  real0.proprio = real0.proprio.index({Slice(0, 1)});
  real0.actions = real0.actions.index({Slice(0, 1)});
  real0.mask = torch::ones({1, 2});
  auto alone = m->Forward(real0, LossWeights{}).outputs.at("actions");  // [1,2,2]
  EXPECT_TRUE(AllClose(padded.index({Slice(0, 1), Slice(2, 4)}), alone, 1e-6));
  // a real step's target does count
  b2.actions.index_put_({1, 3}, 0.9);
  EXPECT_GT(std::abs(Loss(*m, b2) - loss), 1e-6);
  // samples without action targets (video-only data) are left out too
  Batch video = b;
  video.action_valid = torch::tensor({1.f, 0.f});
  Batch video2 = video;
  video2.actions = b.actions.clone();
  video2.actions.index_put_({1}, 0.5);
  EXPECT_NEAR(Loss(*m, video), Loss(*m, video2), 1e-7);
  // holes in the mask are not left padding
  Batch holes = b;
  holes.mask = torch::tensor({{1.f, 0.f, 1.f, 1.f}, {1.f, 1.f, 1.f, 1.f}});
  EXPECT_THROW(m->Forward(holes, LossWeights{}), c10::Error);
}

TEST(BcRnn, ActIsTheLastStepOfForward) {
  torch::manual_seed(4);
  BcRnn m(SmallConfig());
  m->eval();
  torch::NoGradGuard ng;
  Batch b = RandomBatch(2, 4);
  b.mask.index_put_({0, Slice(0, 1)}, 0.0);  // a left-padded episode start beside a full window
  auto a = m->Act(b);
  ASSERT_EQ(a.sizes(), torch::IntArrayRef({2, 2}));
  EXPECT_TRUE(AllClose(a, m->Forward(b, LossWeights{}).outputs.at("actions").select(1, 3), 1e-6));
  // no mask = every step real
  Batch full = RandomBatch(2, 3);
  auto a_full = m->Act(full);
  full.mask = torch::Tensor();
  EXPECT_TRUE(AllClose(m->Act(full), a_full, 1e-6));
  // a longer window slides: only the last horizon = 4 steps count
  Batch longer = RandomBatch(2, 7);
  EXPECT_TRUE(AllClose(m->Act(longer), m->Act(Steps(longer, 3, 7)), 1e-6));
  // and the history inside the horizon does count
  Batch other = longer;
  other.obs["state"] = longer.obs.at("state").clone();
  other.obs["state"].index_put_({Slice(), 4}, 3.0);
  EXPECT_FALSE(AllClose(m->Act(other), m->Act(longer), 1e-4));
}

TEST(BcRnn, ApplyTuneStyles) {
  torch::manual_seed(5);
  auto c = SmallConfig();
  c.action_head.hidden_layers = 1;
  BcRnn m(c);
  plex::testing::ExpectExecutorTuneStyles(*m,
                                          {"rnn.weight_ih_l0", "rnn.weight_hh_l0", "rnn.bias_ih_l0", "rnn.bias_hh_l0"},
                                          {"rnn.weight_ih_l1", "rnn.weight_hh_l1", "rnn.bias_ih_l1", "rnn.bias_hh_l1"});
}

TEST(BcRnn, TwoCamerasAndProprioFeedTheLstm) {
  torch::manual_seed(6);
  auto c = SmallConfig();
  plex::testing::UseTinyImages(&c.obs, {"agentview", "robot0_eye_in_hand"});
  auto m = std::dynamic_pointer_cast<BcRnnImpl>(MakePolicy(c));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->named_parameters()["rnn.weight_ih_l0"].size(1), 2 * 8 + 3);  // camera features + proprio
  Batch b = RandomBatch(2, 4);
  b.obs.clear();
  b.obs["agentview"] = torch::randint(0, 256, {2, 4, 3, 16, 16}, torch::kUInt8);
  b.obs["robot0_eye_in_hand"] = torch::randint(0, 256, {2, 4, 3, 16, 16}, torch::kUInt8);
  b.mask.index_put_({1, 0}, 0.0);
  auto out = m->Forward(b, LossWeights{});
  EXPECT_EQ(out.outputs.at("actions").sizes(), torch::IntArrayRef({2, 4, 2}));
  out.losses.at("total").backward();
  for (const char* cam : {"agentview", "robot0_eye_in_hand"})
    EXPECT_TRUE(m->obs_encoder->camera(cam)->fc->weight.grad().defined()) << cam;
  TuneConfig t;
  t.image_encoder = "none";
  m->ApplyTune(t);
  for (const auto& p : m->obs_encoder->parameters()) EXPECT_FALSE(p.requires_grad());
  EXPECT_TRUE(m->named_parameters()["rnn.weight_ih_l0"].requires_grad());
  m->eval();
  torch::NoGradGuard ng;
  EXPECT_EQ(m->Act(b).sizes(), torch::IntArrayRef({2, 2}));
}

}  // namespace
}  // namespace plex::models
