// The generalisation protocol end to end on a tiny instance: data, EX, PL, every condition,
// the results files; a rerun resumes without retraining and gives the same table.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/experiment/generalization.h"
#include "tests/datasets/test_util.h"
#include "tests/tiny_configs.h"

namespace plex::experiment {
namespace {

namespace fs = std::filesystem;

GeneralizationConfig Tiny() {
  GeneralizationConfig c;
  c.seeds = {3};
  c.data.video_tasks = "reach,push";
  c.data.target_tasks = "door-lock";
  c.data.video_episodes = 2;
  c.data.play_episodes = 2;
  c.data.target_episodes = 3;
  c.data.play_valid_episodes = 1;
  c.data.video_valid_episodes = 1;
  c.data.image_size = 16;
  c.data.max_episode_steps = 12;
  c.data.threads = 1;
  plex::testing::UseTinyExperimentModel(&c.model, "corner");
  c.sampler.context = 4;
  c.sampler.batch_size = 4;
  c.sampler.threads = 0;
  c.sampler.valid_fraction = 0;
  for (auto* t : {&c.ex, &c.pl, &c.ft, &c.bc}) {
    t->iterations = 2;
    t->steps_per_iteration = 2;
    t->warmup_steps = 1;
    t->valid_batches = 0;
  }
  c.ex.valid_batches = c.pl.valid_batches = 1;  // the held-out diagnostics
  c.eval.episodes = 2;
  c.eval.num_envs = 2;
  c.eval.threads = 1;
  c.eval.max_steps = 10;
  c.eval.video_episodes = {1};
  return c;
}

TEST(Generalization, RunsEveryConditionWritesResultsAndResumes) {
  plex::testing::TempDir d;
  const auto cfg = Tiny();
  cfg.Validate("tiny");
  const auto rows = RunGeneralization(cfg, d / "exp");
  ASSERT_EQ(rows.size(), 5u);  // 1 task x 5 conditions x 1 seed
  for (const auto& r : rows) {
    EXPECT_EQ(r.task, "door-lock");
    EXPECT_EQ(r.seed, 3u);
    EXPECT_GE(r.success, 0.0);
    EXPECT_LE(r.success, 1.0);
    if (r.condition == "plex_ft_video" || r.condition == "plex_ft_full" || r.condition == "plex_bc") {
      EXPECT_GE(r.best_iteration, 1) << r.condition;
      EXPECT_EQ(std::count(r.detail.begin(), r.detail.end(), ' '), 1) << r.detail;  // a score per iteration
    }
  }
  for (const char* f : {"results.md", "results.csv", "results_runs.csv", "results.png", "data/play/door-lock.hdf5",
                        "data/video/push.hdf5", "seed_3/ex/done.json", "seed_3/pl/checkpoints/best/model.pt",
                        "seed_3/door-lock/ex_zero_shot.json", "seed_3/door-lock/plex_zero_shot_episodes.csv",
                        "seed_3/door-lock/plex_ft_video/eval_iter_002.csv", "seed_3/door-lock/plex_bc/loss.png"})
    EXPECT_TRUE(fs::exists(d / ("exp/" + std::string(f)))) << f;
  EXPECT_FALSE(fs::is_empty(d / "exp/seed_3/door-lock/plex_zero_shot_videos"));
  const std::string md = ReadFile(d / "exp/results.md");
  EXPECT_NE(md.find("| door-lock "), std::string::npos) << md;
  // labels come from the config (3 target demos), and the claims' paired comparisons follow
  EXPECT_NE(md.find("PLEX FT 3 video demos"), std::string::npos) << md;
  EXPECT_EQ(md.find("10 video demos"), std::string::npos) << md;
  EXPECT_NE(md.find("PLEX zero-shot vs EX-only zero-shot"), std::string::npos) << md;
  EXPECT_NE(md.find("1 seed, 2 ep."), std::string::npos) << md;                // one seed: the interval over episodes
  for (const auto& r : rows) EXPECT_EQ(r.outcomes.size(), 2u) << r.condition;  // per-episode outcomes

  // the protocol's hand-offs: PL starts from EX's latest checkpoint, FT from PL's latest
  EXPECT_NE(ReadFile(d / "exp/seed_3/pl/config.yaml").find("seed_3/ex/checkpoints/latest"), std::string::npos);
  EXPECT_NE(ReadFile(d / "exp/seed_3/door-lock/plex_ft_video/config.yaml").find("seed_3/pl/checkpoints/latest"),
            std::string::npos);
  // FT trains on every target demo; EX on every play episode, validated on separate ones
  EXPECT_NE(ReadFile(d / "exp/seed_3/door-lock/plex_ft_full/config.yaml").find("split: train"), std::string::npos);
  EXPECT_NE(ReadFile(d / "exp/seed_3/ex/config.yaml").find("play_valid"), std::string::npos);
  EXPECT_TRUE(fs::exists(d / "exp/data/play_valid/door-lock.hdf5"));
  EXPECT_TRUE(fs::exists(d / "exp/data/video_valid/push.hdf5"));
  // FT on full demos also tunes the executor's last block (and head): more trainable parameters
  auto trainable = [&](const std::string& run) {
    return nlohmann::json::parse(ReadFile(d / ("exp/seed_3/door-lock/" + run + "/run.json")))
        .at("trainable_parameters")
        .get<int64_t>();
  };
  EXPECT_GT(trainable("plex_ft_full"), trainable("plex_ft_video"));
  // every pretraining run reports its diagnostics, in the log's table and in metrics.json
  const std::string diag = ReadFile(d / "exp/diagnostics.csv");
  EXPECT_NE(diag.find("3,ex,"), std::string::npos) << diag;
  EXPECT_NE(diag.find("3,pl,"), std::string::npos) << diag;
  EXPECT_NE(ReadFile(d / "exp/seed_3/ex/metrics.json").find("diag_action_r2"), std::string::npos);
  EXPECT_NE(ReadFile(d / "exp/seed_3/pl/metrics.json").find("diag_future_copy_mse"), std::string::npos);
  // the per-run rows read back as written
  const auto back = ReadResultRows(d / "exp/results_runs.csv");
  ASSERT_EQ(back.size(), rows.size());
  EXPECT_EQ(back[2].condition, rows[2].condition);
  EXPECT_DOUBLE_EQ(back[2].success, rows[2].success);

  // a rerun skips every finished step (no training: the run directories are untouched)
  const auto stamp = fs::last_write_time(d / "exp/seed_3/pl/checkpoints/best/model.pt");
  const auto again = RunGeneralization(cfg, d / "exp");
  ASSERT_EQ(again.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_DOUBLE_EQ(again[i].success, rows[i].success) << rows[i].condition;
  EXPECT_EQ(fs::last_write_time(d / "exp/seed_3/pl/checkpoints/best/model.pt"), stamp);
  EXPECT_EQ(ReadFile(d / "exp/results.md"), md);
  // ... but a finished stage made with another config is not silently reused
  auto changed = cfg;
  changed.ex.lr = 1e-3;
  EXPECT_THROW(RunGeneralization(changed, d / "exp"), UserError);
  // handing on the best checkpoint instead changes what PL starts from: not the finished PL
  changed = cfg;
  changed.handoff = "best";
  EXPECT_THROW(RunGeneralization(changed, d / "exp"), UserError);
}

TEST(Generalization, ShippedConfigsLoad) {
  for (const char* name : {"quickstart", "cpu", "paper"}) {
    const auto c = LoadGeneralizationConfig(std::string(PLEX_SOURCE_DIR) + "/experiments/metaworld_generalization/" +
                                            name + ".yaml");
    EXPECT_EQ(c.model.kind, "plex") << name;
    EXPECT_EQ(c.ft.tune.planner, "last_block") << name;  // the stage presets survive the file's keys
    EXPECT_EQ(c.pl.tune.image_encoder, "none") << name;
    EXPECT_EQ(c.handoff, "latest") << name;
    EXPECT_TRUE(c.finetune_on_all_demos) << name;
    EXPECT_EQ(c.ft_full_executor, "last_block") << name;
    EXPECT_EQ(c.data.play_valid_episodes > 0, true) << name;  // EX's diagnostics need held-out play
  }
  // the reference's PL goals (the window's own trajectory) unless a config says otherwise
  EXPECT_EQ(GeneralizationConfig().sampler.goal_source, "same");
  EXPECT_EQ(GeneralizationConfig().sampler.valid_fraction, 0.0);
  EXPECT_EQ(LoadGeneralizationConfig(std::string(PLEX_SOURCE_DIR) + "/experiments/metaworld_generalization/cpu.yaml",
                                     {"seeds=[4]"})
                .seeds,
            std::vector<uint64_t>{4});
}

TEST(Generalization, ConfigErrorsNameTheKey) {
  auto c = Tiny();
  c.conditions = {"plex_zero_shot", "nope"};
  try {
    c.Validate("exp.yaml");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("exp.yaml: key 'conditions[1]': invalid value 'nope'"), std::string::npos);
  }
  c = Tiny();
  c.ft.stage = "bc";
  EXPECT_THROW(c.Validate("exp.yaml"), UserError);
  c = Tiny();
  c.model.kind = "dt";
  EXPECT_THROW(c.Validate("exp.yaml"), UserError);
}

}  // namespace
}  // namespace plex::experiment
