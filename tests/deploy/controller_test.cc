// The deployment API: incremental embeddings give the same actions as re-encoding the raw
// window, batched histories are independent, EX-only bypasses the planner, bad input is named.
#include "plex/deploy/controller.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "datasets/io/returns.h"
#include "plex/checkpoint/checkpoint.h"
#include "plex/core/error.h"
#include "plex/models/plex_model.h"
#include "plex/models/registry.h"
#include "tests/golden.h"
#include "tests/random_observation.h"
#include "tests/tiny_configs.h"

namespace plex::deploy {
namespace {

using models::ModelConfig;
using plex::testing::AllClose;

constexpr int kImage = 16;

ModelConfig TinyPlex(const std::string& position, bool mask_actions) {
  ModelConfig c;
  c.kind = "plex";
  c.hidden = 16;
  plex::testing::UseTinyImages(&c.obs, {"corner"});
  c.proprio_dim = 3;
  c.action_dim = 2;
  c.masked = mask_actions ? std::vector<std::string>{"proprio", "action"} : std::vector<std::string>{};
  for (auto* t : {&c.planner, &c.executor}) {
    t->layers = 2;
    t->heads = 2;
    t->context = 4;
    t->position = position;
    t->max_timestep = 100;
  }
  c.seed = 3;
  return c;
}

std::shared_ptr<models::PolicyImpl> Make(const ModelConfig& c) {
  torch::manual_seed(7);
  auto m = models::MakePolicy(c);
  m->eval();
  return m;
}

envs::Observation RandomObs(std::mt19937* rng, int size = kImage, int proprio = 3) {
  return plex::testing::RandomObservation(rng, size, proprio);
}

torch::Tensor ImageTensor(const envs::Image& img) {  // [3,H,W] uint8
  return torch::from_blob(const_cast<uint8_t*>(img.rgb.data()), {img.height, img.width, 3}, torch::kUInt8)
      .permute({2, 0, 1})
      .clone();
}

torch::Tensor ToTensor(const std::vector<double>& v) { return torch::tensor(v, torch::kDouble).to(torch::kFloat); }

// The reference behaviour: the raw window of everything since Reset, left padded to K by
// PadWindow inside Act, actions = what was returned (0 for the current step).
class RawWindow {
 public:
  explicit RawWindow(const envs::Observation& goal) : goal_(ImageTensor(goal.images[0])) {}
  torch::Tensor Act(models::PolicyImpl& m, const envs::Observation& obs, int64_t A) {
    images_.push_back(ImageTensor(obs.images[0]));
    proprio_.push_back(ToTensor(obs.proprio));
    actions_.push_back(torch::zeros({A}));
    const int64_t T = images_.size();
    models::Batch w;
    w.obs["corner"] = torch::stack(images_).unsqueeze(0);  // [1,T,3,H,W]
    w.goal["corner"] = goal_.unsqueeze(0);                 // [1,3,H,W]
    w.proprio = torch::stack(proprio_).unsqueeze(0);       // [1,T,P]
    w.actions = torch::stack(actions_).unsqueeze(0);       // [1,T,A]
    w.mask = torch::ones({1, T});
    w.timesteps = torch::arange(T, torch::kLong).unsqueeze(0);
    torch::NoGradGuard no_grad;
    auto a = m.Act(w)[0];  // [A]
    actions_.back() = a.clone();
    return a;
  }

 private:
  torch::Tensor goal_;
  std::vector<torch::Tensor> images_, proprio_, actions_;
};

class IncrementalTest : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

// incremental == incremental:false == PlexModelImpl::Act on the raw window, over more than K
// steps (the window slides and the padding disappears)
TEST_P(IncrementalTest, MatchesReencodingTheRawWindow) {
  const auto& [position, mask_actions] = GetParam();
  auto model = Make(TinyPlex(position, mask_actions));
  std::mt19937 rng(11);
  const auto goal = RandomObs(&rng);
  Controller inc(model, {});
  ControllerOptions full_opt;
  full_opt.incremental = false;
  Controller full(model, full_opt);
  inc.Reset(goal);
  full.Reset(goal);
  RawWindow raw(goal);
  ASSERT_EQ(inc.context(), 4);
  torch::Tensor first;
  for (int t = 0; t < 10; ++t) {
    const auto obs = RandomObs(&rng);
    auto a_inc = ToTensor(inc.Act(obs));
    auto a_full = ToTensor(full.Act(obs));
    auto a_raw = raw.Act(*model, obs, 2);
    EXPECT_TRUE(AllClose(a_inc, a_raw, 1e-5)) << position << " step " << t;
    EXPECT_TRUE(AllClose(a_full, a_raw, 1e-5)) << position << " step " << t;
    if (t == 0) first = a_inc;
  }
  // Reset starts a fresh history: the first action comes back
  inc.Reset(goal);
  std::mt19937 again(11);
  RandomObs(&again);
  EXPECT_TRUE(AllClose(ToTensor(inc.Act(RandomObs(&again))), first, 1e-6));
}

INSTANTIATE_TEST_SUITE_P(Positions, IncrementalTest,
                         ::testing::Combine(::testing::Values("relative", "absolute", "global"), ::testing::Bool()));

// one batched model call per step == one policy per env, also when envs skip steps
TEST(DeployPolicy, BatchedHistoriesAreIndependent) {
  auto model = Make(TinyPlex("global", /*mask_actions=*/false));
  std::mt19937 rng(5);
  ControllerOptions o;
  o.num_envs = 3;
  Controller batched(model, o);
  std::vector<Controller> singles;
  for (int i = 0; i < 3; ++i) singles.emplace_back(model, ControllerOptions{});
  for (int i = 0; i < 3; ++i) {
    const auto goal = RandomObs(&rng);
    batched.Reset(i, goal);
    singles[i].Reset(goal);
  }
  for (int t = 0; t < 7; ++t) {
    // env 1 sits out steps 2 and 3 (a finished episode waiting); order is not sorted
    std::vector<int> active = (t == 2 || t == 3) ? std::vector<int>{2, 0} : std::vector<int>{1, 2, 0};
    std::vector<envs::Observation> obs;
    for (size_t k = 0; k < active.size(); ++k) obs.push_back(RandomObs(&rng));
    std::vector<const envs::Observation*> ptrs;
    for (const auto& x : obs) ptrs.push_back(&x);
    auto acts = batched.ActBatch(active, ptrs);
    ASSERT_EQ(acts.size(), active.size());
    for (size_t k = 0; k < active.size(); ++k)
      EXPECT_TRUE(AllClose(ToTensor(acts[k]), ToTensor(singles[active[k]].Act(obs[k])), 1e-5))
          << "step " << t << " env " << active[k];
  }
  EXPECT_THROW(batched.ActBatch({0, 0}, {nullptr, nullptr}), UserError);
  EXPECT_THROW(batched.ActBatch({3}, {nullptr}), UserError);
}

// EX-only: the executor with the goal's image embedding as every step's target; the planner
// is never run, so zeroing its weights changes PLEX's actions and leaves EX-only's alone
TEST(DeployPolicy, ExOnlySkipsThePlanner) {
  auto model = Make(TinyPlex("relative", /*mask_actions=*/true));
  std::mt19937 rng(9);
  const auto goal = RandomObs(&rng);
  std::vector<envs::Observation> steps;
  for (int t = 0; t < 6; ++t) steps.push_back(RandomObs(&rng));
  auto run = [&](const std::string& mode, bool incremental) {
    ControllerOptions o;
    o.mode = mode;
    o.incremental = incremental;
    Controller p(model, o);
    p.Reset(goal);
    std::vector<torch::Tensor> out;
    for (const auto& s : steps) out.push_back(ToTensor(p.Act(s)));
    return torch::stack(out);  // [T,A]
  };
  const auto plex = run("plex", true), ex = run("ex_only", true), ex_raw = run("ex_only", false);
  EXPECT_FALSE(AllClose(plex, ex, 1e-4));
  EXPECT_TRUE(AllClose(ex, ex_raw, 1e-5));
  {
    torch::NoGradGuard g;
    for (auto& p : std::dynamic_pointer_cast<models::PlexModelImpl>(model)->planner->parameters()) p.zero_();
  }
  EXPECT_TRUE(AllClose(run("ex_only", true), ex, 1e-6));
  EXPECT_FALSE(AllClose(run("plex", true), plex, 1e-4));

  // baselines have no executor to run alone
  ModelConfig mlp = TinyPlex("relative", true);
  mlp.kind = "mlp_bc";
  mlp.mlp_hidden = {8};
  ControllerOptions o;
  o.mode = "ex_only";
  EXPECT_THROW(Controller p(Make(mlp), o), UserError);
}

// DT takes the raw path: Controller == DecisionTransformerImpl::Act on the padded window
TEST(DeployPolicy, DecisionTransformerUsesTheRawWindow) {
  ModelConfig c = TinyPlex("global", /*mask_actions=*/false);
  c.kind = "dt";
  c.action_head.hidden_layers = 0;
  auto model = Make(c);
  std::mt19937 rng(2);
  const auto goal = RandomObs(&rng);
  Controller p(model, {});
  p.Reset(goal);
  RawWindow raw(goal);
  for (int t = 0; t < 6; ++t) {
    const auto obs = RandomObs(&rng);
    EXPECT_TRUE(AllClose(ToTensor(p.Act(obs)), raw.Act(*model, obs, 2), 1e-5)) << "step " << t;
  }
}

// Records the returns-to-go of every window it acts on; acts 0.
class ReturnsProbe : public models::PolicyImpl {
 public:
  using PolicyImpl::PolicyImpl;
  models::PolicyOutput Forward(const models::Batch&, const models::LossWeights&) override { return {}; }
  torch::Tensor Act(const models::Batch& w) override {
    seen.push_back(w.returns.clone());  // [B,K,1]
    return torch::zeros({w.mask.size(0), config_.action_dim});
  }
  void ApplyTune(const models::TuneConfig&) override {}
  std::vector<models::ReferenceName> ReferenceNames() const override { return {}; }
  std::vector<torch::Tensor> seen;
};

// DT convention: the return-to-go starts at target_return and drops by each reward; the model
// sees it over return_scale, padding 0
TEST(DeployPolicy, ReturnToGoDropsByTheRewardsReceived) {
  ModelConfig c = TinyPlex("global", /*mask_actions=*/true);
  c.kind = "dt";
  c.condition_on_returns = true;
  auto probe = std::make_shared<ReturnsProbe>(c);
  ControllerOptions o;
  o.num_envs = 2;
  o.target_return = 10;
  o.return_scale = 2;
  Controller p(probe, o);
  std::mt19937 rng(4);
  const auto goal = RandomObs(&rng);
  p.Reset(0, goal);
  p.Reset(1, goal);
  const auto obs = RandomObs(&rng);
  p.ActBatch({0, 1}, {&obs, &obs});
  p.AddReward(0, 3);  // env 1 gets nothing
  p.ActBatch({0, 1}, {&obs, &obs});
  p.AddReward(0, 1.5);
  p.ActBatch({0}, {&obs});
  ASSERT_EQ(probe->seen.size(), 3u);
  const auto last = probe->seen[2][0].squeeze(-1);  // env 0's window [K]
  EXPECT_TRUE(AllClose(last, torch::tensor({0.0f, 5.0f, 3.5f, 2.75f}), 1e-6)) << last;
  EXPECT_TRUE(AllClose(probe->seen[1][1].squeeze(-1), torch::tensor({0.0f, 0.0f, 5.0f, 5.0f}), 1e-6));
  o.return_scale = 0;
  EXPECT_THROW(Controller(probe, o), UserError);
  EXPECT_THROW(p.AddReward(2, 1.0), UserError);
}

// The reference's convention (sparse -1/0 rewards from the success flags, discount g): the
// deployment update R <- (R - r) / g inverts the training recursion, so a history fed a demo's
// flags from that demo's return sees exactly the returns-to-go it was trained on
TEST(DeployPolicy, DiscountedSparseReturnToGoRetracesTheTrainingReturns) {
  ModelConfig c = TinyPlex("global", /*mask_actions=*/true);
  c.kind = "dt";
  c.condition_on_returns = true;
  c.planner.context = c.executor.context = 6;
  auto probe = std::make_shared<ReturnsProbe>(c);
  datasets::RewardTrace demo{"demo", {}, {0, 0, 0, 1, 1}};
  datasets::RewardTrace failed{"failed", {}, {0, 0}};  // puts min -1 into the set, as data would
  const double g = 0.9;
  const auto rtg = datasets::ReturnsToGo({demo, failed}, "sparse", g)[0];  // [5]
  ControllerOptions o;
  o.num_envs = 2;
  o.return_scale = 4;
  o.reward_type = "sparse";
  o.return_discount = g;
  Controller p(probe, o);
  std::mt19937 rng(4);
  const auto goal = RandomObs(&rng);
  const auto obs = RandomObs(&rng);
  p.Reset(0, goal);
  p.Reset(1, goal);
  p.SetTargetReturn(0, rtg[0]);  // env 1 keeps target_return (0)
  for (size_t t = 0; t < demo.successes.size(); ++t) {
    p.ActBatch({0, 1}, {&obs, &obs});
    p.AddReward(0, /*reward=*/7.0, demo.successes[t]);  // sparse ignores the env's reward
    p.AddReward(1, 7.0, false);
  }
  const auto seen0 = probe->seen.back()[0].squeeze(-1);  // env 0's last window [6]
  std::vector<float> want{0.0f};                         // padding
  for (double v : rtg) want.push_back(static_cast<float>(v / 4));
  EXPECT_TRUE(AllClose(seen0, torch::tensor(want), 1e-6)) << seen0 << "\n" << torch::tensor(want);
  // env 1: 0, then (0 + 1) / g, ((0 + 1) / g + 1) / g, ...
  double r = 0;
  for (int t = 0; t < 5; ++t) {
    EXPECT_NEAR(probe->seen.back()[1][1 + t][0].item<float>(), r / 4, 1e-5) << t;
    r = (r + 1) / g;
  }
  EXPECT_NEAR(rtg[0], -1 - g - g * g, 1e-12);  // success from step 3: the tail adds 0
  // sparse rewards come from the flags: the flagless form is refused; targets only before acting
  EXPECT_THROW(p.AddReward(0, 1.0), UserError);
  EXPECT_THROW(p.SetTargetReturn(0, 1.0), UserError);
  o.return_discount = 0;
  EXPECT_THROW(Controller(probe, o), UserError);
  o.return_discount = 1;
  o.reward_type = "dense";
  EXPECT_THROW(Controller(probe, o), UserError);
}

// BC-RNN takes the raw path too: the left-padded K-step window acts as the unpadded history
// (the LSTM starts from the zero state at the first real step) and slides past K
TEST(DeployPolicy, BcRnnUsesTheRawWindow) {
  ModelConfig c = TinyPlex("relative", /*mask_actions=*/true);
  c.kind = "bc_rnn";
  c.masked = {"action"};  // proprio is an input
  plex::testing::UseTinyRnn(&c);
  auto model = Make(c);
  std::mt19937 rng(5);
  const auto goal = RandomObs(&rng);
  Controller p(model, {});
  p.Reset(goal);
  RawWindow raw(goal);
  for (int t = 0; t < 7; ++t) {
    const auto obs = RandomObs(&rng);
    EXPECT_TRUE(AllClose(ToTensor(p.Act(obs)), raw.Act(*model, obs, 2), 1e-5)) << "step " << t;
  }
}

// a checkpoint directory gives the policy back, same actions
TEST(DeployPolicy, FromCheckpoint) {
  auto model = Make(TinyPlex("relative", true));
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("plex_deploy_ckpt_" + std::to_string(::getpid()))).string();
  checkpoint::SavePolicyCheckpoint(*model, {}, dir);
  Controller a(model, {});
  Controller b = Controller::FromCheckpoint(dir);
  std::mt19937 rng(4);
  const auto goal = RandomObs(&rng);
  a.Reset(goal);
  b.Reset(goal);
  for (int t = 0; t < 3; ++t) {
    const auto obs = RandomObs(&rng);
    EXPECT_TRUE(AllClose(ToTensor(a.Act(obs)), ToTensor(b.Act(obs)), 1e-6));
  }
  std::filesystem::remove_all(dir);
  EXPECT_THROW(Controller::FromCheckpoint(dir), UserError);
}

TEST(DeployPolicy, BadObservationsAreNamed) {
  auto model = Make(TinyPlex("relative", true));
  Controller p(model, {});
  std::mt19937 rng(1);
  auto expect_error = [](const std::function<void()>& f, const std::vector<std::string>& parts) {
    try {
      f();
      ADD_FAILURE() << "no UserError";
    } catch (const UserError& e) {
      for (const auto& s : parts) EXPECT_NE(std::string(e.what()).find(s), std::string::npos) << e.what();
    }
  };
  const auto big = RandomObs(&rng, 32);
  expect_error([&] { p.Reset(big); }, {"goal", "camera 'corner'", "[32,32,3]", "[16,16,3]"});
  p.Reset(RandomObs(&rng));
  expect_error([&] { p.Act(big); }, {"camera 'corner'", "[32,32,3]", "[16,16,3]"});
  envs::Observation none = RandomObs(&rng);
  none.images.clear();
  expect_error([&] { p.Act(none); }, {"0 images", "corner"});
  expect_error([&] { p.Act(RandomObs(&rng, kImage, 5)); }, {"proprio has 5 values", "proprio_dim = 3"});
  Controller fresh(model, {});
  expect_error([&] { fresh.Act(RandomObs(&rng)); }, {"before Reset"});
  ControllerOptions o;
  o.device = "no-such-device";
  expect_error([&] { Controller bad(model, o); }, {"no-such-device"});
}

}  // namespace
}  // namespace plex::deploy
