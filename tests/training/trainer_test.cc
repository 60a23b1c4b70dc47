// The trainer: stage presets and strict configs, exact resume, checkpoints, metrics, the
// embedding cache in PL and masked action losses in mixed batches.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "datasets/io/robomimic.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/models/freezing.h"
#include "plex/models/registry.h"
#include "plex/training/trainer.h"
#include "tests/datasets/test_util.h"
#include "tests/error_of.h"

namespace plex::training {
namespace {

namespace fs = std::filesystem;
using plex::testing::ErrorOf;
using plex::testing::TempDir;
using plex::testing::TinyEpisode;

// A tiny task file: 6 demos of 16x16 frames, 3-D proprio, 2-D actions.
std::string WriteDemos(const TempDir& dir, const std::string& name, int salt = 0) {
  datasets::RobomimicWriter w(dir / name, datasets::WriterOptions{});
  for (int i = 0; i < 6; ++i) w.Add(TinyEpisode("demo_" + std::to_string(i), 8 + i, 16, 16, 5, salt + i));
  w.Finish({});
  return dir / name;
}

std::string RunYaml(const std::string& data, const std::string& stage, const std::string& modality = "full") {
  return R"(
model:
  hidden: 16
  obs: {kind: image, image: {cameras: [corner], image_size: 16, crop_size: 12, trunk: light,
                             light_channels: 4, keypoints: 4, feature_dim: 8}}
  proprio_dim: 3
  action_dim: 2
  masked: [action]
  planner: {layers: 1, heads: 2, context: 4}
  executor: {layers: 1, heads: 2, context: 4}
data:
  context: 4
  batch_size: 3
  valid_fraction: 0.34
  threads: 1
  datasets: [{path: )" +
         data + ", modality: " + modality + R"(, proprio_keys: [proprio]}]
train:
  stage: )" +
         stage + R"(
  iterations: 3
  steps_per_iteration: 4
  warmup_steps: 3
  valid_batches: 2
  log_every: 2
)";
}

torch::Tensor Flat(models::PolicyImpl& p) {
  std::vector<torch::Tensor> v;
  for (const auto& t : p.parameters()) v.push_back(t.detach().flatten());
  return torch::cat(v);
}

// metrics.csv minus its last column (steps_per_s, a timing)
std::string WithoutTiming(const std::string& csv) {
  std::string out, line;
  std::istringstream in(csv);
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

TEST(TrainConfig, StagePresetsAndOverrides) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  auto c = ParseRunConfig(RunYaml(data, "ft"), "run.yaml");
  EXPECT_EQ(c.train.tune.planner, "last_block");
  EXPECT_EQ(c.train.tune.image_encoder, "none");
  EXPECT_EQ(c.train.tune.executor, "none");
  // a tune key in the file (or --set) overrides one style of the preset
  c = ParseRunConfig(RunYaml(data, "ft"), "run.yaml", {"train.tune.executor=last_block", "train.lr=1e-3"});
  EXPECT_EQ(c.train.tune.executor, "last_block");
  EXPECT_EQ(c.train.tune.planner, "last_block");
  EXPECT_DOUBLE_EQ(c.train.lr, 1e-3);
  EXPECT_EQ(ParseRunConfig(RunYaml(data, "pl"), "r").train.tune.planner, "all");
  EXPECT_EQ(ParseRunConfig(RunYaml(data, "ex"), "r").train.tune.planner, "none");
  // strict: unknown keys and bad values name the key
  try {
    ParseRunConfig(RunYaml(data, "ex"), "run.yaml", {"train.lrr=1"});
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("run.yaml (with --set train.lrr=1): key 'train.lrr': unknown key"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseRunConfig(RunYaml(data, "ex"), "r", {"train.stage=xx"}), UserError);
  EXPECT_THROW(ParseRunConfig(RunYaml(data, "ex"), "r", {"train.iterations=0"}), UserError);
  EXPECT_THROW(ParseRunConfig(RunYaml(data, "ex"), "r", {"nokey"}), UserError);
  EXPECT_THROW(ParseRunConfig(RunYaml(data, "ex"), "r", {"data.context=9"}), UserError);  // > model context
}

TEST(Trainer, InterruptedAndResumedRunEndsWithTheSameWeights) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  const auto cfg = ParseRunConfig(RunYaml(data, "bc"), "run.yaml");
  TrainerOptions quiet;
  quiet.progress = false;
  torch::Tensor straight;
  {
    Trainer t(cfg, d / "a", quiet);
    const auto r = t.Run();
    ASSERT_EQ(r.iterations.size(), 3u);
    straight = Flat(t.policy()).clone();
  }
  {
    TrainerOptions stop = quiet;
    stop.stop_after_steps = 6;  // mid iteration 2: latest holds iteration 1
    Trainer t(cfg, d / "b", stop);
    EXPECT_TRUE(t.Run().iterations.size() == 1);
  }
  TrainerOptions resume = quiet;
  resume.resume = true;
  Trainer t(cfg, d / "b", resume);
  const auto r = t.Run();
  ASSERT_EQ(r.iterations.size(), 3u);
  EXPECT_TRUE(torch::equal(straight, Flat(t.policy())));
  // ... and a run that did not stop differs from a freshly initialised model
  auto fresh = models::MakePolicy(cfg.model);
  EXPECT_FALSE(torch::equal(straight, Flat(*fresh)));
  // the same metrics rows (no duplicates after the resume), timing aside
  EXPECT_EQ(WithoutTiming(ReadFile(d / "a/metrics.csv")), WithoutTiming(ReadFile(d / "b/metrics.csv")));
}

TEST(Trainer, WritesCheckpointsMetricsAndRunRecord) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  TrainerOptions quiet;
  quiet.progress = false;
  Trainer t(ParseRunConfig(RunYaml(data, "ex"), "run.yaml"), d / "run", quiet);
  const auto r = t.Run();
  for (const char* f : {"config.yaml", "run.json", "metrics.csv", "metrics.json", "checkpoints/latest/model.pt",
                        "checkpoints/latest/optimizer.pt", "checkpoints/best/config.yaml",
                        "checkpoints/iter_001/model.pt", "checkpoints/iter_003/meta.json"})
    EXPECT_TRUE(fs::exists(d / ("run/" + std::string(f)))) << f;
  EXPECT_NE(ReadFile(d / "run/run.json").find(FileHash(data)), std::string::npos);
  const std::string csv = ReadFile(d / "run/metrics.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "step,iteration,split,lr,loss,diag_action_const_mse,diag_action_mse,diag_action_r2,diag_action_r2_0,"
            "diag_action_r2_1,diag_action_steps,loss_grounded,steps_per_s");
  EXPECT_NE(csv.find(",valid,"), std::string::npos);
  // warmup: the LR of step 2 is 2/3 of the base LR
  EXPECT_NE(csv.find("2,1,train,0.000333"), std::string::npos) << csv;
  // EX trains the executor and the encoders, never the planner
  auto loaded = checkpoint::LoadPolicy(r.best_checkpoint);
  auto init = models::MakePolicy(ParseRunConfig(RunYaml(data, "ex"), "r").model);
  auto named_init = init->named_parameters();
  bool encoder_moved = false;
  for (const auto& kv : loaded->named_parameters()) {
    const bool same = torch::equal(kv.value(), named_init[kv.key()]);
    if (kv.key().rfind("planner.", 0) == 0) {
      EXPECT_TRUE(same) << kv.key();
    }
    if (kv.key().rfind("obs_encoder.", 0) == 0 && !same) encoder_moved = true;
  }
  EXPECT_TRUE(encoder_moved);
  EXPECT_EQ(checkpoint::LoadCheckpointMeta(r.latest_checkpoint).step, 12);
}

// Episodes whose frames show where a bright square is and whose actions say where it goes
// next: the action is exactly what the next frame tells.
std::string WriteMovingSquare(const TempDir& dir, const std::string& name, int episodes, uint64_t seed) {
  datasets::RobomimicWriter w(dir / name, datasets::WriterOptions{});
  std::mt19937_64 gen(seed);
  std::uniform_int_distribution<int> step(-2, 2), start(3, 10);
  for (int i = 0; i < episodes; ++i) {
    datasets::Episode e = TinyEpisode("demo_" + std::to_string(i), 24, 16, 16, 20, i);
    auto& im = e.images["corner_image"].data;
    std::fill(im.begin(), im.end(), 0);
    int x = start(gen), y = start(gen);
    e.actions.data.clear();
    for (int64_t t = 0; t < e.length; ++t) {
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          for (int c = 0; c < 3; ++c) im[((t * 16 + y + dy) * 16 + x + dx) * 3 + c] = 255;
      const int nx = std::clamp(x + step(gen), 1, 14), ny = std::clamp(y + step(gen), 1, 14);
      // the action says where the square goes: the next frame shows it
      e.actions.data.push_back((nx - 7.5f) / 6.5f);
      e.actions.data.push_back((ny - 7.5f) / 6.5f);
      x = nx, y = ny;
    }
    w.Add(e);
  }
  w.Finish({});
  return dir / name;
}

// The diagnostics say whether the executor learned inverse dynamics: after EX training on
// informative frames its held-out R^2 is high; the same model before training (near-constant
// outputs) scores about 0 or below; the constant baseline is the held-out actions' variance.
TEST(Trainer, DiagnosticsSeparateAnExecutorThatLearnedFromOneThatDidNot) {
  TempDir d;
  const std::string data = WriteMovingSquare(d, "square.hdf5", 12, 5);
  auto run = [&](const std::string& dir, int steps) {
    TrainerOptions quiet;
    quiet.progress = false;
    Trainer t(
        ParseRunConfig(RunYaml(data, "ex", "visuomotor"), "run.yaml",
                       {"model.obs.image.crop_size=16", "data.batch_size=16", "data.valid_fraction=0.25",
                        "train.iterations=1", "train.steps_per_iteration=" + std::to_string(steps), "train.lr=2e-3",
                        "train.warmup_steps=20", "train.valid_batches=4", "model.executor.resid_dropout=0",
                        "model.executor.attn_dropout=0", "model.executor.embd_dropout=0"}),
        d / dir, quiet);
    return t.Run().iterations.back().diagnostics;
  };
  const auto learned = run("learned", 300);
  const auto untrained = run("untrained", 1);
  for (const auto* diag : {&learned, &untrained}) {
    ASSERT_TRUE(diag->count("action_r2")) << "no diagnostics";
    EXPECT_GT(diag->at("action_steps"), 100);
    EXPECT_NEAR(diag->at("action_const_mse"), learned.at("action_const_mse"), 1e-6);  // the same held-out actions
  }
  EXPECT_GT(learned.at("action_r2_0"), 0.5);  // about 0.87 here
  EXPECT_GT(learned.at("action_r2_1"), 0.5);  // about 0.96
  EXPECT_LT(learned.at("action_mse"), 0.5 * learned.at("action_const_mse"));
  EXPECT_LT(untrained.at("action_r2"), 0.1);
  EXPECT_GT(untrained.at("action_mse"), 0.9 * untrained.at("action_const_mse"));
  const auto j = nlohmann::json::parse(ReadFile(d / "learned/diagnostics.json"));
  EXPECT_NEAR(j.at("action_r2").get<double>(), learned.at("action_r2"), 1e-9);
}

TEST(Trainer, PlannerStageReadsTheEmbeddingCacheAndMatchesImages) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  TrainerOptions quiet;
  quiet.progress = false;
  torch::Tensor with_cache, without;
  for (const char* mode : {"auto", "off"}) {
    auto cfg = ParseRunConfig(RunYaml(data, "pl", "video"), "run.yaml",
                              {std::string("train.embedding_cache=") + mode, "model.obs.image.crop_size=16"});
    Trainer t(cfg, d / (std::string("pl_") + mode), quiet);
    t.Run();
    (std::string(mode) == "auto" ? with_cache : without) = Flat(t.policy()).clone();
  }
  EXPECT_TRUE(fs::exists(d / "cache"));
  // with crop = image size the crop is the identity, so cached features give the same training
  EXPECT_TRUE(torch::allclose(with_cache, without, 1e-5, 1e-6));
  // stage on a video-only dataset that needs actions is refused up front
  EXPECT_THROW(Trainer(ParseRunConfig(RunYaml(data, "ex", "video"), "r"), d / "x", quiet), UserError);
}

TEST(Trainer, MixedBatchesLeaveVideoSamplesOutOfTheActionLoss) {
  models::ModelConfig c = ParseRunConfig(RunYaml("x.hdf5", "bc"), "r").model;
  auto p = models::MakePolicy(c);
  p->eval();
  std::vector<datasets::Episode> eps{TinyEpisode("demo_0", 9, 16, 16, 5, 0), TinyEpisode("demo_1", 9, 16, 16, 5, 1)};
  datasets::DatasetConfig dc;
  dc.path = "(memory)";
  datasets::SamplerConfig sc;
  sc.context = 4;
  sc.batch_size = 4;
  sc.valid_fraction = 0;
  datasets::WindowSampler s(sc, {datasets::TrajectoryStore::FromEpisodes(eps, dc, "reach")});
  models::Batch b = s.Sample(datasets::Split::kTrain, 0).batch;
  torch::NoGradGuard ng;
  const auto w = models::StageLossWeights("bc");
  const double all = p->Forward(b, w).losses.at("predicted").item<double>();
  // corrupting the targets of a sample marked as having no actions changes nothing
  models::Batch m = b;
  m.action_valid = torch::tensor({1.f, 0.f, 1.f, 1.f});
  m.actions = b.actions.clone();
  m.actions[1].fill_(5.0);
  const double masked = p->Forward(m, w).losses.at("predicted").item<double>();
  models::Batch only = b;
  only.action_valid = torch::tensor({1.f, 0.f, 1.f, 1.f});
  EXPECT_NEAR(masked, p->Forward(only, w).losses.at("predicted").item<double>(), 1e-6);
  models::Batch corrupted = b;
  corrupted.actions = m.actions;
  EXPECT_GT(std::abs(p->Forward(corrupted, w).losses.at("predicted").item<double>() - all), 1e-3);
}

TEST(Trainer, BaselinesTrainThroughTheSameTrainer) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  TrainerOptions quiet;
  quiet.progress = false;
  for (const char* kind : {"dt", "mlp_bc", "bc_rnn"}) {
    auto cfg = ParseRunConfig(RunYaml(data, "bc"), "run.yaml",
                              {std::string("model.kind=") + kind, "data.lookahead=0", "model.mlp_hidden=[16]",
                               "model.rnn.hidden=8", "model.rnn.horizon=4"});
    Trainer t(cfg, d / kind, quiet);
    const auto before = Flat(t.policy()).clone();
    const auto r = t.Run();
    ASSERT_EQ(r.iterations.size(), 3u) << kind;
    EXPECT_TRUE(std::isfinite(r.iterations.back().valid_loss)) << kind;
    EXPECT_FALSE(torch::equal(before, Flat(t.policy()))) << kind;
    EXPECT_EQ(checkpoint::LoadPolicy(r.best_checkpoint)->config().kind, kind);
  }
  // a planner-less model with a look-ahead window is refused with the key named
  EXPECT_THROW(ParseRunConfig(RunYaml(data, "bc"), "r", {"model.kind=dt"}), UserError);
}

TEST(Checkpoint, LoadingRefusesMismatchedWeights) {
  TempDir d;
  models::ModelConfig c = ParseRunConfig(RunYaml("x.hdf5", "bc"), "r").model;
  auto p = models::MakePolicy(c);
  checkpoint::SavePolicyCheckpoint(*p, {}, d / "ck");
  auto q = checkpoint::LoadPolicy(d / "ck");
  EXPECT_TRUE(torch::equal(Flat(*p), Flat(*q)));
  c.hidden = 32;
  c.planner.heads = 2;
  auto other = models::MakePolicy(c);
  try {
    checkpoint::LoadWeightsInto(*other, d / "ck");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("has shape"), std::string::npos) << e.what();
  }
  EXPECT_THROW(checkpoint::LoadPolicy(d / "nothing"), UserError);
}

// A flipped byte or a truncation in any checkpoint file is found by the hashes meta.json
// records, before the file is parsed: never a silently wrong weight.
TEST(Checkpoint, AFlippedByteOrATruncationIsACorruptionNamingTheFile) {
  TempDir d;
  auto p = models::MakePolicy(ParseRunConfig(RunYaml("x.hdf5", "bc"), "r").model);
  checkpoint::SavePolicyCheckpoint(*p, {}, d / "ck");
  const std::string model = d / "ck/model.pt";
  std::string bytes = ReadFile(model);
  const std::string good = bytes;
  bytes[bytes.size() / 2] ^= 0x01;
  WriteFileAtomic(model, bytes);
  EXPECT_NE(ErrorOf([&] { checkpoint::LoadPolicy(d / "ck"); }).find("ck/model.pt: content hash"), std::string::npos);
  WriteFileAtomic(model, good.substr(0, good.size() - 100));
  EXPECT_NE(ErrorOf([&] { checkpoint::LoadPolicy(d / "ck"); }).find("bytes, meta.json records"), std::string::npos);
  WriteFileAtomic(model, good);
  WriteFileAtomic(d / "ck/config.yaml", ReadFile(d / "ck/config.yaml") + "# edited\n");
  EXPECT_NE(ErrorOf([&] { checkpoint::LoadPolicy(d / "ck"); }).find("ck/config.yaml"), std::string::npos);
}

TEST(Checkpoint, ADirectoryThatIsNotACheckpointIsNeverReplaced) {
  TempDir d;
  WriteFileAtomic(d / "results/mine.txt", "user data");
  auto p = models::MakePolicy(ParseRunConfig(RunYaml("x.hdf5", "bc"), "r").model);
  EXPECT_NE(
      ErrorOf([&] { checkpoint::SavePolicyCheckpoint(*p, {}, d / "results"); }).find("not a checkpoint directory"),
      std::string::npos);
  EXPECT_EQ(ReadFile(d / "results/mine.txt"), "user data");
}

// A second run into a used run directory would mix two runs' checkpoints and metrics: it needs
// --resume or --overwrite, and --overwrite leaves none of the first run's iter_NNN behind.
TEST(Trainer, AUsedRunDirectoryNeedsResumeOrOverwrite) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  auto cfg = ParseRunConfig(RunYaml(data, "bc"), "run.yaml");
  TrainerOptions quiet;
  quiet.progress = false;
  Trainer(cfg, d / "run", quiet).Run();
  ASSERT_TRUE(fs::exists(d / "run/checkpoints/iter_003"));
  EXPECT_NE(ErrorOf([&] { Trainer(cfg, d / "run", quiet); }).find("run: the run directory is not empty"),
            std::string::npos);
  cfg.train.iterations = 1;
  TrainerOptions overwrite = quiet;
  overwrite.overwrite = true;
  Trainer(cfg, d / "run", overwrite).Run();
  EXPECT_TRUE(fs::exists(d / "run/checkpoints/iter_001"));
  EXPECT_FALSE(fs::exists(d / "run/checkpoints/iter_003"));
}

// A kill between the two renames that replace checkpoints/latest leaves latest.old-PID: the
// resume restores it and continues, instead of starting fresh.
TEST(Trainer, ResumeUsesTheCheckpointMovedAsideByAKilledWrite) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  const auto cfg = ParseRunConfig(RunYaml(data, "bc"), "run.yaml");
  TrainerOptions quiet;
  quiet.progress = false;
  torch::Tensor straight;
  {
    Trainer t(cfg, d / "a", quiet);
    t.Run();
    straight = Flat(t.policy()).clone();
  }
  TrainerOptions stop = quiet;
  stop.stop_after_steps = 9;  // latest holds iteration 2 (step 8)
  Trainer(cfg, d / "b", stop).Run();
  fs::rename(d / "b/checkpoints/latest", d / "b/checkpoints/latest.old-999999999");
  fs::create_directories(d / "b/checkpoints/latest.tmp-999999999");  // the unfinished new one
  TrainerOptions resume = quiet;
  resume.resume = true;
  Trainer t(cfg, d / "b", resume);
  EXPECT_EQ(checkpoint::LoadCheckpointMeta(d / "b/checkpoints/latest").step, 8);
  t.Run();
  EXPECT_TRUE(torch::equal(straight, Flat(t.policy())));
  EXPECT_FALSE(fs::exists(d / "b/checkpoints/latest.tmp-999999999"));
}

// trainer.json edited by hand (step -100) trained with a negative learning rate, then hung
TEST(Trainer, ResumeRefusesAnEditedTrainerState) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  const auto cfg = ParseRunConfig(RunYaml(data, "bc"), "run.yaml");
  TrainerOptions stop;
  stop.progress = false;
  stop.stop_after_steps = 5;
  Trainer(cfg, d / "run", stop).Run();
  const std::string file = d / "run/checkpoints/latest/trainer.json";
  auto j = nlohmann::json::parse(ReadFile(file));
  j["step"] = -100;
  WriteFileAtomic(file, j.dump());
  TrainerOptions resume;
  resume.progress = false;
  resume.resume = true;
  EXPECT_NE(ErrorOf([&] { Trainer(cfg, d / "run", resume); }).find("latest/trainer.json"), std::string::npos);
}

// the data against the model before any step: named, not a LibTorch error from forward()
TEST(Trainer, DataThatDoesNotFitTheModelIsNamedBeforeTraining) {
  TempDir d;
  const std::string data = WriteDemos(d, "reach.hdf5");
  auto cfg = ParseRunConfig(RunYaml(data, "bc"), "run.yaml");
  TrainerOptions quiet;
  quiet.progress = false;
  cfg.model.obs.image.image_size = 32;
  cfg.model.obs.image.crop_size = 28;
  EXPECT_NE(
      ErrorOf([&] { Trainer(cfg, d / "r1", quiet); }).find("images are 16x16, but model.obs.image.image_size is 32"),
      std::string::npos);
  cfg = ParseRunConfig(RunYaml(data, "bc"), "run.yaml");
  cfg.model.obs.image.cameras = {"agentview"};
  EXPECT_NE(ErrorOf([&] { Trainer(cfg, d / "r2", quiet); }).find("cameras names 'agentview'"), std::string::npos);
  cfg = ParseRunConfig(RunYaml(data, "bc"), "run.yaml");
  cfg.model.proprio_dim = 7;
  EXPECT_NE(ErrorOf([&] { Trainer(cfg, d / "r3", quiet); }).find("proprio has 3 dims, but model.proprio_dim is 7"),
            std::string::npos);
}

}  // namespace
}  // namespace plex::training
