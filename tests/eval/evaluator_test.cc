// Closed-loop evaluation: results independent of num_envs / threads, episode bookkeeping,
// success detection (with a scripted oracle policy), videos, goals from demo files, errors.
#include "plex/eval/evaluator.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>

#include <fstream>
#include <set>

#include "datasets/io/gen_data.h"
#include "envs/registry.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/models/registry.h"
#include "tests/tiny_configs.h"

namespace plex::eval {
namespace {

namespace fs = std::filesystem;
using models::ModelConfig;

envs::EnvSpec ReachSpec() {
  envs::EnvConfig c;
  c.task = "reach";
  c.render = false;
  return envs::MakeEnv(c)->spec();
}

std::shared_ptr<models::PolicyImpl> TinyPlex() {
  const auto spec = ReachSpec();
  ModelConfig c;
  c.kind = "plex";
  c.hidden = 16;
  plex::testing::UseTinyImages(&c.obs, {"corner"});
  c.proprio_dim = spec.proprio_dim;
  c.action_dim = spec.action_dim;
  c.masked = {"action"};  // proprio is used: the observation path sees both inputs
  for (auto* t : {&c.planner, &c.executor}) {
    t->layers = 1;
    t->heads = 2;
    t->context = 4;
  }
  torch::manual_seed(1);
  return models::MakePolicy(c);
}

// A scripted policy behind the model interface: a low-dim "model" that reads the state and
// runs the reach expert on it (or sends zero actions), so success is known to happen.
class ReachOracle : public models::PolicyImpl {
 public:
  ReachOracle(const ModelConfig& c, bool move) : PolicyImpl(c), expert_(envs::MakeExpert("reach")), move_(move) {}
  models::PolicyOutput Forward(const models::Batch&, const models::LossWeights&) override {
    throw std::logic_error("ReachOracle is not trainable");
  }
  torch::Tensor Act(const models::Batch& w) override {
    auto state = w.obs.at("state").select(1, w.length() - 1).to(torch::kDouble).contiguous();  // [B,F]
    const int64_t B = state.size(0), F = state.size(1);
    auto out = torch::zeros({B, config_.action_dim});
    for (int64_t b = 0; b < B && move_; ++b) {
      envs::Observation o;
      o.state.assign(state[b].data_ptr<double>(), state[b].data_ptr<double>() + F);
      const auto a = expert_->Act(o);
      for (int i = 0; i < config_.action_dim; ++i) out[b][i] = a[i];
    }
    return out;  // [B,A]
  }
  void ApplyTune(const models::TuneConfig&) override {}
  std::vector<models::ReferenceName> ReferenceNames() const override { return {}; }

 private:
  std::unique_ptr<envs::Expert> expert_;
  bool move_;
};

std::shared_ptr<models::PolicyImpl> Oracle(bool move) {
  const auto spec = ReachSpec();
  ModelConfig c;
  c.kind = "mlp_bc";
  c.obs.kind = "lowdim";
  c.obs.lowdim_dim = spec.state_dim;
  c.proprio_dim = spec.proprio_dim;
  c.action_dim = spec.action_dim;
  c.planner.context = 3;
  return std::make_shared<ReachOracle>(c, move);
}

// The oracle conditioned on returns, recording the newest (timestep, return-to-go) of every
// window it acts on.
class ReturnsOracle : public ReachOracle {
 public:
  using ReachOracle::ReachOracle;
  torch::Tensor Act(const models::Batch& w) override {
    const int64_t K = w.length();
    for (int64_t b = 0; b < w.mask.size(0); ++b)
      seen.emplace_back(w.timesteps[b][K - 1].item<int64_t>(), w.returns[b][K - 1][0].item<double>());
    return ReachOracle::Act(w);
  }
  std::vector<std::pair<int64_t, double>> seen;
};

std::shared_ptr<ReturnsOracle> ReturnsModel(bool move) {
  auto c = Oracle(move)->config();
  c.condition_on_returns = true;
  return std::make_shared<ReturnsOracle>(c, move);
}

EvalConfig Small(int episodes, int num_envs, int threads) {
  EvalConfig c;
  c.task = "reach";
  c.episodes = episodes;
  c.max_steps = 20;
  c.num_envs = num_envs;
  c.threads = threads;
  c.goal_demos_count = 2;
  return c;
}

void ExpectSameEpisodes(const EvalResult& a, const EvalResult& b) {
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (size_t i = 0; i < a.episodes.size(); ++i) {
    EXPECT_EQ(a.episodes[i].seed, b.episodes[i].seed) << i;
    EXPECT_EQ(a.episodes[i].success, b.episodes[i].success) << i;
    EXPECT_EQ(a.episodes[i].length, b.episodes[i].length) << i;
    EXPECT_EQ(a.episodes[i].first_success, b.episodes[i].first_success) << i;
  }
  EXPECT_EQ(a.env_steps, b.env_steps);
  EXPECT_EQ(a.success_rate, b.success_rate);
}

TEST(Evaluator, EpisodeBookkeepingAndDeterminism) {
  auto model = TinyPlex();
  const auto one = Evaluate(model, Small(5, 1, 1));
  ASSERT_EQ(one.episodes.size(), 5u);
  int64_t steps = 0;
  for (int i = 0; i < 5; ++i) {
    const auto& e = one.episodes[i];
    EXPECT_EQ(e.episode, i);
    EXPECT_EQ(e.seed, 1000u + i);
    EXPECT_GE(e.length, 1);
    EXPECT_LE(e.length, 20);
    if (!e.success) {
      EXPECT_EQ(e.length, 20) << "a failed episode runs to the horizon";
    }
    steps += e.length;
  }
  EXPECT_EQ(one.env_steps, steps);
  EXPECT_GT(one.env_steps_per_s(), 0);
  EXPECT_EQ(one.goal_fallbacks, 0) << "the reach expert reaches its goal";
  ExpectSameEpisodes(one, Evaluate(model, Small(5, 3, 2)));
  ExpectSameEpisodes(one, Evaluate(model, Small(5, 3, 1)));
  auto ex = Small(5, 2, 2);
  ex.mode = "ex_only";
  model->train();  // as a trainer's model is mid-run
  EXPECT_EQ(Evaluate(model, ex).episodes.size(), 5u);
  EXPECT_TRUE(model->is_training()) << "the model's mode is given back";
}

// success = the flag held success_hold steps in a row; episode lengths depend on the seed, so
// equal tables across num_envs / threads also show that seeds and slots are not mixed up
TEST(Evaluator, DetectsSuccessAndEndsTheEpisode) {
  auto c = Small(4, 1, 1);
  c.max_steps = 200;
  const auto moving = Evaluate(Oracle(true), c);
  EXPECT_EQ(moving.success_rate, 1.0);
  std::set<int> lengths;
  for (const auto& e : moving.episodes) {
    EXPECT_TRUE(e.success);
    EXPECT_GT(e.first_success, 0);
    EXPECT_EQ(e.length, e.first_success + c.success_hold - 1) << "the reach oracle holds the goal";
    lengths.insert(e.length);
  }
  EXPECT_GT(lengths.size(), 1u) << "seeds give different goal positions";
  c.success_hold = 2;
  const auto quick = Evaluate(Oracle(true), c);
  for (size_t i = 0; i < quick.episodes.size(); ++i) EXPECT_EQ(quick.episodes[i].length, moving.episodes[i].length - 3);
  c.success_hold = 5;
  c.num_envs = 3;
  c.threads = 2;
  ExpectSameEpisodes(moving, Evaluate(Oracle(true), c));

  const auto still = Evaluate(Oracle(false), c);
  EXPECT_EQ(still.success_rate, 0.0);
  for (const auto& e : still.episodes) {
    EXPECT_FALSE(e.success);
    EXPECT_EQ(e.first_success, -1);
    EXPECT_EQ(e.length, c.max_steps);
  }
}

// target_return_draw uniform: episode i's target is drawn from its env seed, within the range,
// different between episodes, the same for any model and batch layout; the model sees it over
// return_scale, then (R - r) / g with the sparse reward (-1: the still oracle never succeeds)
TEST(Evaluator, UniformTargetReturnsPerEpisodeSeed) {
  auto c = Small(4, 1, 1);
  c.max_steps = 6;
  c.target_return_draw = "uniform";
  c.target_return_low = -50;
  c.target_return_high = -10;
  c.return_scale = 2;
  c.reward_type = "sparse";
  c.return_discount = 0.9;
  auto model = ReturnsModel(false);
  const auto r = Evaluate(model, c);
  std::set<double> targets;
  for (const auto& e : r.episodes) {
    EXPECT_EQ(e.target_return, EpisodeTargetReturn(c, e.seed));
    EXPECT_GE(e.target_return, -50);
    EXPECT_LE(e.target_return, -10);
    targets.insert(e.target_return);
  }
  EXPECT_EQ(targets.size(), 4u) << "one draw per episode";
  // one env: the model's calls are the episodes' steps in order
  ASSERT_EQ(model->seen.size(), 4u * 6);
  for (int ep = 0; ep < 4; ++ep) {
    double want = r.episodes[ep].target_return;
    for (int t = 0; t < 6; ++t) {
      const auto& [step, seen] = model->seen[ep * 6 + t];
      EXPECT_EQ(step, t);
      EXPECT_NEAR(seen * 2, want, 1e-4) << ep << " " << t;
      want = (want + 1) / 0.9;
    }
  }
  // deterministic per episode seed: another model, three envs side by side, the same targets
  auto side = c;
  side.num_envs = 3;
  side.threads = 2;
  const auto again = Evaluate(Oracle(true), side);
  for (size_t i = 0; i < again.episodes.size(); ++i)
    EXPECT_EQ(again.episodes[i].target_return, r.episodes[i].target_return) << i;
  // another episode seed range draws other targets; fixed gives target_return to every episode
  auto shifted = c;
  shifted.seed += 100;
  EXPECT_NE(EpisodeTargetReturn(shifted, shifted.seed), r.episodes[0].target_return);
  c.target_return_draw = "fixed";
  c.target_return = 7;
  EXPECT_EQ(EpisodeTargetReturn(c, 1234), 7);
}

TEST(Evaluator, WritesVideosAndCsv) {
  const fs::path dir = fs::temp_directory_path() / ("plex_eval_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  auto c = Small(3, 2, 2);
  c.video_episodes = {1};
  c.video_dir = dir.string();
  c.video_size = 32;
  const auto r = Evaluate(TinyPlex(), c);
  EXPECT_TRUE(r.episodes[0].video.empty());
  EXPECT_TRUE(r.episodes[2].video.empty());
  const std::string video = r.episodes[1].video;
  const std::string verdict = r.episodes[1].success ? "success" : "failure";
  EXPECT_EQ(fs::path(video).filename().string(), "reach-ep001-" + verdict + ".mp4");
  ASSERT_TRUE(fs::exists(video));
  const std::string bytes = ReadFile(video);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(4, 4), "ftyp") << "an MP4 container";
  for (const auto& f : fs::directory_iterator(dir))
    EXPECT_EQ(f.path().string(), video) << "no temporary files left behind";

  const std::string csv = (dir / "episodes.csv").string();
  WriteEpisodesCsv(r, csv);
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "episode,seed,success,length,first_success,video");
  std::getline(in, line);
  EXPECT_EQ(line, "0,1000," + std::to_string(r.episodes[0].success) + "," + std::to_string(r.episodes[0].length) + "," +
                      std::to_string(r.episodes[0].first_success) + ",");
  std::getline(in, line);
  EXPECT_NE(line.find(video), std::string::npos);
  fs::remove_all(dir);
}

TEST(Evaluator, GoalsFromADemoFile) {
  const fs::path dir = fs::temp_directory_path() / ("plex_eval_demos_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  datasets::GenDataOptions g;
  g.tasks = "reach";
  g.kind = "target";
  g.episodes = 2;
  g.out_dir = dir.string();
  g.threads = 1;
  g.image_size = 16;
  g.progress = false;
  datasets::GenerateData(g);
  auto c = Small(2, 2, 1);
  c.goal_source = "demos";
  c.goal_demos = (dir / "reach.hdf5").string();
  const auto r = Evaluate(TinyPlex(), c);
  EXPECT_EQ(r.episodes.size(), 2u);
  EXPECT_EQ(r.goal_fallbacks, 0);
  c.goal_demos_count = 1;
  c.goal_demos_first = 1;  // the second demo alone fits
  EXPECT_EQ(Evaluate(TinyPlex(), c).episodes.size(), 2u);
  c.goal_demos_count = 2;  // demos 1 and 2 of a file of 2 do not
  EXPECT_THROW(Evaluate(TinyPlex(), c), UserError);
  c.goal_demos_first = 0;
  c.goal_demos_count = 3;
  try {
    Evaluate(TinyPlex(), c);
    ADD_FAILURE() << "3 goal demos from a file of 2";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("reach.hdf5"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Evaluator, BadConfigsAreUserErrors) {
  auto model = TinyPlex();
  auto expect_error = [&](const EvalConfig& c, const std::string& part) {
    try {
      Evaluate(model, c);
      ADD_FAILURE() << "no UserError for " << part;
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  auto c = Small(2, 1, 1);
  c.task = "no-such-task";
  expect_error(c, "unknown task 'no-such-task'");
  c = Small(2, 1, 1);
  c.video_episodes = {0};
  expect_error(c, "video_dir");
  c.video_dir = "/tmp";
  c.video_episodes = {2};
  expect_error(c, "video_episodes");
  c = Small(2, 1, 1);
  c.goal_source = "demos";
  expect_error(c, "goal_demos");
  c = Small(0, 1, 1);
  expect_error(c, "episodes");
  c = Small(2, 1, 1);
  c.target_return_draw = "uniform";
  c.target_return_low = 1;
  c.target_return_high = 0;
  expect_error(c, "key 'eval.target_return_high'");
  c = Small(2, 1, 1);
  c.return_discount = 1.5;
  expect_error(c, "key 'eval.return_discount'");
}

}  // namespace
}  // namespace plex::eval
