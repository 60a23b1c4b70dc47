// The positional-encoding ablation end to end on a tiny Sawyer instance: data, every
// (task, n, variant, seed) run, the results files, nested demo subsets, resume; the shipped
// Panda configs parse.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <tuple>

#include "datasets/sampling/sampler.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/experiment/ablation.h"
#include "tests/temp_dir.h"
#include "tests/tiny_configs.h"

namespace plex::experiment {
namespace {

namespace fs = std::filesystem;

AblationConfig Tiny() {
  AblationConfig c;
  c.seeds = {5};
  c.tasks = {"door-lock", "reach"};
  c.ttd_sizes = {2, 3};
  c.variants = {"plex_rel", "dt_global_returns"};
  c.data.suite = "sawyer";
  c.data.demos = 5;  // 3 training + 2 goal demos
  c.data.cameras = {"corner"};
  c.data.image_size = 16;
  c.data.max_episode_steps = 12;
  c.data.threads = 1;
  for (auto* m : {&c.plex_model, &c.dt_model}) plex::testing::UseTinyExperimentModel(m, "corner");
  c.sampler.context = 4;
  c.sampler.batch_size = 4;
  c.sampler.threads = 0;
  c.sampler.return_scale = 10;
  c.train.iterations = 2;
  c.train.steps_per_iteration = 2;
  c.train.warmup_steps = 1;
  c.eval.episodes = 2;
  c.eval.num_envs = 2;
  c.eval.threads = 1;
  c.eval.max_steps = 10;
  c.eval.goal_demos_count = 2;
  return c;
}

TEST(Ablation, RunsEveryCombinationWritesResultsAndResumes) {
  plex::testing::TempDir d;
  const auto cfg = Tiny();
  cfg.Validate("tiny");
  const std::string out = d / "abl";
  const auto rows = RunAblation(cfg, out);
  ASSERT_EQ(rows.size(), 8u);  // 2 tasks x 2 sizes x 2 variants x 1 seed
  std::set<std::tuple<std::string, int, std::string>> seen;
  for (const auto& r : rows) {
    EXPECT_TRUE(seen.insert({r.task, r.demos, r.condition}).second) << r.task << " " << r.demos << " " << r.condition;
    EXPECT_EQ(r.seed, 5u);
    EXPECT_GE(r.success, 0.0);
    EXPECT_LE(r.success, 1.0);
    EXPECT_EQ(r.episodes, 2);
    EXPECT_GE(r.best_iteration, 1);
    EXPECT_EQ(std::count(r.detail.begin(), r.detail.end(), ' '), 1) << r.detail;  // a score per iteration
  }
  for (const char* task : {"door-lock", "reach"})
    for (int n : {2, 3})
      for (const char* v : {"plex_rel", "dt_global_returns"})
        EXPECT_TRUE(seen.count({task, n, v})) << task << " " << n << " " << v;
  for (const char* f :
       {"results.md", "results.csv", "results_runs.csv", "results.png", "results_door-lock.png", "results_reach.png",
        "data/door-lock.hdf5", "data/reach.hdf5", "seed_5/reach/n3/dt_global_returns/done.json",
        "seed_5/door-lock/n2/plex_rel/eval_iter_002.csv"})
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  // the variants' models: relative PLEX, returns-conditioned DT with global positions
  const std::string plex_yaml = ReadFile(out + "/seed_5/reach/n2/plex_rel/config.yaml");
  const std::string dt_yaml = ReadFile(out + "/seed_5/reach/n2/dt_global_returns/config.yaml");
  EXPECT_NE(plex_yaml.find("position: relative"), std::string::npos);
  EXPECT_NE(dt_yaml.find("kind: dt"), std::string::npos);
  EXPECT_NE(dt_yaml.find("position: global"), std::string::npos);
  EXPECT_NE(dt_yaml.find("condition_on_returns: true"), std::string::npos);
  const std::string md = ReadFile(out + "/results.md");
  EXPECT_NE(md.find("DT, global PE, returns"), std::string::npos) << md;
  EXPECT_NE(md.find("| reach "), std::string::npos) << md;
  const auto back = ReadResultRows(out + "/results_runs.csv");
  ASSERT_EQ(back.size(), rows.size());
  EXPECT_EQ(back[3].demos, rows[3].demos);
  EXPECT_EQ(back[3].condition, rows[3].condition);

  // the n-demo training sets: the first n demos of the task's file, nested
  std::vector<std::string> previous;
  for (int n : cfg.ttd_sizes) {
    auto store = datasets::TrajectoryStore::Load(AblationDataset(cfg, out, "door-lock", n));
    datasets::SamplerConfig sc = cfg.sampler;
    datasets::WindowSampler s(sc, {store});
    std::vector<std::string> names;
    for (int i : s.Indices(datasets::Split::kTrain, 0)) names.push_back(store->traj(i).name);
    ASSERT_EQ(names.size(), static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) EXPECT_EQ(names[i], "demo_" + std::to_string(i));
    EXPECT_TRUE(std::equal(previous.begin(), previous.end(), names.begin()));
    previous = names;
  }

  // dt_global_returns: the reference's returns (sparse -1/0, discount 0.999) in training; the
  // variants without returns keep the defaults
  EXPECT_NE(dt_yaml.find("reward_type: sparse"), std::string::npos) << dt_yaml;
  EXPECT_NE(dt_yaml.find("return_discount: 0.999"), std::string::npos) << dt_yaml;
  EXPECT_NE(plex_yaml.find("reward_type: native"), std::string::npos) << plex_yaml;
  // its evaluation targets: uniform in [min, max] of the returns of the n training demos, which
  // are the training returns-to-go at step 0 (the sampler's, on the run's data)
  for (int n : cfg.ttd_sizes) {
    const auto returns = AblationDemoReturns(cfg, out + "/data/door-lock.hdf5", n);
    ASSERT_EQ(returns.size(), static_cast<size_t>(n));
    datasets::SamplerConfig sc = cfg.sampler;
    datasets::WindowSampler s(sc, {datasets::TrajectoryStore::Load(AblationDataset(cfg, out, "door-lock", n))});
    s.FillReturns();
    for (int i = 0; i < n; ++i) {
      EXPECT_DOUBLE_EQ(returns[i], s.ReturnsToGo(0, i).front()) << i;
      EXPECT_LT(returns[i], 0) << "sparse returns are <= 0, and demos start unsuccessful";
    }
    const auto e = AblationEval(cfg, out, "door-lock", n, "dt_global_returns", 5);
    EXPECT_EQ(e.target_return_draw, "uniform");
    EXPECT_EQ(e.target_return_low, *std::min_element(returns.begin(), returns.end()));
    EXPECT_EQ(e.target_return_high, *std::max_element(returns.begin(), returns.end()));
    EXPECT_EQ(e.reward_type, "sparse");
    EXPECT_EQ(e.return_discount, 0.999);
    EXPECT_EQ(e.return_scale, 10);
    for (uint64_t seed = e.seed; seed < e.seed + 20; ++seed) {
      EXPECT_GE(eval::EpisodeTargetReturn(e, seed), e.target_return_low);
      EXPECT_LE(eval::EpisodeTargetReturn(e, seed), e.target_return_high);
    }
    // the other modes: the best demo's return, or target_return, for every episode
    auto best = cfg;
    best.target_return_mode = "best_demo";
    const auto eb = AblationEval(best, out, "door-lock", n, "dt_global_returns", 5);
    EXPECT_EQ(eb.target_return_draw, "fixed");
    EXPECT_EQ(eb.target_return, e.target_return_high);
    auto fixed = cfg;
    fixed.target_return_mode = "fixed";
    fixed.target_return = -42;
    EXPECT_EQ(AblationEval(fixed, out, "door-lock", n, "dt_global_returns", 5).target_return, -42);
    // without returns: the defaults (the DT's convention), a fixed target nobody reads
    const auto ep = AblationEval(cfg, out, "door-lock", n, "plex_rel", 5);
    EXPECT_EQ(ep.target_return_draw, "fixed");
    EXPECT_EQ(ep.reward_type, "native");
  }

  // a rerun trains nothing and gives the same table
  const std::string ckpt = out + "/seed_5/door-lock/n3/dt_global_returns/checkpoints/best/model.pt";
  const auto stamp = fs::last_write_time(ckpt);
  const auto again = RunAblation(cfg, out);
  ASSERT_EQ(again.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_DOUBLE_EQ(again[i].success, rows[i].success) << i;
  EXPECT_EQ(fs::last_write_time(ckpt), stamp);
  EXPECT_EQ(ReadFile(out + "/results.md"), md);

  // --finished-only: a run without done.json is left out, not trained
  const std::string last = out + "/seed_5/reach/n3/dt_global_returns";
  fs::remove(last + "/done.json");
  const auto finished = RunAblation(cfg, out, /*finished_only=*/true);
  EXPECT_EQ(finished.size(), rows.size() - 1);
  EXPECT_FALSE(fs::exists(last + "/done.json"));
  EXPECT_EQ(ReadResultRows(out + "/results_runs.csv").size(), rows.size() - 1);
  EXPECT_THROW(RunAblation(cfg, d / "nothing_here", true), UserError);
  auto changed = cfg;
  changed.train.lr = 1e-3;
  EXPECT_THROW(RunAblation(changed, out), UserError);
}

TEST(Ablation, ShippedConfigsLoad) {
  const std::string dir = std::string(PLEX_SOURCE_DIR) + "/experiments/robosuite_ablation/";
  for (const char* name : {"quickstart", "cpu", "paper"}) {
    const auto c = LoadAblationConfig(dir + name + ".yaml");
    EXPECT_EQ(c.data.suite, "panda") << name;
    EXPECT_EQ(c.train.stage, "bc") << name;
    EXPECT_EQ(c.train.tune.planner, "all") << name;  // the stage preset survives the file's keys
    EXPECT_EQ(c.data.cameras, (std::vector<std::string>{"agentview", "robot0_eye_in_hand"})) << name;
    EXPECT_EQ(c.plex_model.action_dim, 7) << name;
    EXPECT_EQ(AblationModel(c, "plex_abs").executor.position, "absolute") << name;
    EXPECT_TRUE(AblationModel(c, "dt_global_returns").condition_on_returns) << name;
    // the reference's returns and targets by default
    EXPECT_EQ(c.sampler.reward_type, "sparse") << name;
    EXPECT_EQ(c.sampler.return_discount, 0.999) << name;
    EXPECT_EQ(c.target_return_mode, "demo_range") << name;
  }
  const auto paper = LoadAblationConfig(dir + "paper.yaml");
  EXPECT_EQ(paper.tasks.size(), 9u);
  EXPECT_EQ(paper.seeds.size(), 10u);
  EXPECT_EQ(paper.ttd_sizes, (std::vector<int>{5, 10, 25, 50, 75}));
  EXPECT_EQ(paper.train.iterations * paper.train.steps_per_iteration, 5000);
  EXPECT_EQ(paper.sampler.batch_size, 256);
  EXPECT_EQ(paper.eval.episodes, 50);
  EXPECT_EQ(paper.eval.max_steps, 700);
  EXPECT_EQ(paper.plex_model.planner.context, 30);
  EXPECT_EQ(paper.dt_model.planner.layers, 4);
  EXPECT_EQ(LoadAblationConfig(dir + "cpu.yaml", {"seeds=[7]"}).seeds, std::vector<uint64_t>{7});
}

TEST(Ablation, ConfigErrorsNameTheKey) {
  auto message = [](const AblationConfig& c) {
    try {
      c.Validate("abl.yaml");
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto c = Tiny();
  c.variants = {"plex_rel", "dt_relative"};
  EXPECT_NE(message(c).find("abl.yaml: key 'variants[1]': invalid value 'dt_relative'"), std::string::npos)
      << message(c);
  c = Tiny();
  c.data.demos = 4;  // 3 training + 2 goals do not fit
  EXPECT_NE(message(c).find("key 'data.demos'"), std::string::npos) << message(c);
  c = Tiny();
  c.train.stage = "ft";
  EXPECT_NE(message(c).find("key 'train.stage'"), std::string::npos) << message(c);
  c = Tiny();
  c.dt_model.kind = "plex";
  EXPECT_NE(message(c).find("key 'dt_model.kind'"), std::string::npos) << message(c);
  c = Tiny();
  c.target_return = 5;  // read only with target_return_mode: fixed
  EXPECT_NE(message(c).find("key 'target_return'"), std::string::npos) << message(c);
  c.target_return_mode = "fixed";
  EXPECT_EQ(message(c), "no error");
  c.sampler.return_discount = 2;
  EXPECT_NE(message(c).find("return_discount"), std::string::npos) << message(c);
}

}  // namespace
}  // namespace plex::experiment
