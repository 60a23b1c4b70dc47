// Window sampling: padding, timesteps, length-proportional draws, goal styles, modalities,
// mixtures, caps, splits, determinism across loader threads, lazy HDF5 reads, the authors'
// Meta-World layout, and strict configs.
#include <gtest/gtest.h>

#include <set>

#include "datasets/io/mw_layout.h"
#include "datasets/io/robomimic.h"
#include "datasets/sampling/pixels.h"
#include "datasets/sampling/sampler.h"
#include "plex/core/error.h"
#include "tests/datasets/test_util.h"

namespace plex::datasets {
namespace {

using plex::testing::TempDir;
using plex::testing::TinyEpisode;

std::shared_ptr<const TrajectoryStore> Store(const std::vector<Episode>& eps, const std::string& modality = "full",
                                             const std::string& task = "reach") {
  DatasetConfig c;
  c.path = "(memory)";
  c.modality = modality;
  return TrajectoryStore::FromEpisodes(eps, c, task);
}

SamplerConfig Config(int K, int L, int B) {
  SamplerConfig c;
  c.context = K;
  c.lookahead = L;
  c.batch_size = B;
  c.valid_fraction = 0;
  c.seed = 3;
  return c;
}

// Pixel (t, y, x, c) of TinyEpisode.
uint8_t Pixel(int64_t t, int y, int x, int c, int salt) {
  return static_cast<uint8_t>((t * 7 + y * 3 + x + c * 50 + salt) % 251);
}

// The vectorised layout change equals the plain loop at every size, tails of every length included.
TEST(Sampler, HwcToChwMovesEveryChannelToItsPlane) {
  for (const auto& [H, W] : std::vector<std::pair<int, int>>{{1, 1}, {1, 5}, {3, 7}, {16, 16}, {84, 84}, {33, 65}}) {
    std::vector<uint8_t> src(H * W * 3), got(H * W * 3, 0), want(H * W * 3);
    for (size_t i = 0; i < src.size(); ++i) src[i] = static_cast<uint8_t>(i * 37 + i / 251);
    for (int c = 0; c < 3; ++c)
      for (int p = 0; p < H * W; ++p) want[c * H * W + p] = src[3 * p + c];
    HwcToChw(src.data(), H, W, got.data());
    EXPECT_EQ(got, want) << H << "x" << W;
  }
}

TEST(Sampler, WindowsAreLeftPaddedWithAbsoluteTimesteps) {
  auto store = Store({TinyEpisode("demo_0", 3, 6, 8, 1, 0), TinyEpisode("demo_1", 20, 6, 8, 5, 1)});
  WindowSampler s(Config(4, 1, 64), {store});
  // later batches reuse the memory of earlier ones (the heap keeps freed blocks): padding must
  // be written as zeros, not left from before
  for (uint64_t seed : {0, 1, 2}) {
    const SampledBatch sb = s.Sample(Split::kTrain, seed);
    const auto& b = sb.batch;
    ASSERT_EQ(b.obs.at("corner").sizes(), (std::vector<int64_t>{64, 5, 3, 6, 8}));
    EXPECT_EQ(b.obs.at("corner").dtype(), torch::kUInt8);
    ASSERT_EQ(b.goal.at("corner").sizes(), (std::vector<int64_t>{64, 3, 6, 8}));
    ASSERT_EQ(b.proprio.sizes(), (std::vector<int64_t>{64, 5, 3}));
    ASSERT_EQ(b.actions.sizes(), (std::vector<int64_t>{64, 5, 2}));
    ASSERT_EQ(b.mask.sizes(), (std::vector<int64_t>{64, 5}));
    auto img = b.obs.at("corner").accessor<uint8_t, 5>();
    bool saw_padding = false;
    for (int i = 0; i < 64; ++i) {
      const WindowRef& r = sb.windows[i];
      const int salt = r.traj;
      for (int k = 0; k < 5; ++k) {
        const int64_t step = r.end - 4 + k;
        const bool real = step >= 0;
        saw_padding |= !real;
        ASSERT_EQ(b.mask[i][k].item<float>(), real ? 1.f : 0.f);
        ASSERT_EQ(b.timesteps[i][k].item<int64_t>(), real ? step : 0);
        ASSERT_EQ(b.proprio[i][k][1].item<float>(), real ? step + 0.25f + salt : 0.f);
        ASSERT_FLOAT_EQ(b.actions[i][k][0].item<float>(), real ? -0.5f + 0.01f * step : 0.f);
        for (int c = 0; c < 3; ++c)
          ASSERT_EQ(img[i][k][c][2][5], real ? Pixel(step, 2, 5, c, salt) : 0) << i << " " << k;
        if (!real) {
          ASSERT_EQ(b.obs.at("corner")[i][k].count_nonzero().item<int64_t>(), 0) << i << " " << k;
        }
      }
    }
    EXPECT_TRUE(saw_padding);
  }
}

TEST(Sampler, TrajectoriesAreDrawnInProportionToLength) {
  auto store = Store({TinyEpisode("demo_0", 10), TinyEpisode("demo_1", 90)});
  WindowSampler s(Config(2, 1, 500), {store});
  int long_one = 0, n = 0;
  for (uint64_t i = 0; i < 8; ++i)
    for (const auto& r : s.Draw(Split::kTrain, i)) {
      long_one += r.traj == 1;
      ++n;
      ASSERT_LT(r.end, r.traj == 1 ? 90 : 10);
    }
  EXPECT_NEAR(static_cast<double>(long_one) / n, 0.9, 0.02);
}

TEST(Sampler, GoalStyles) {
  std::vector<Episode> eps = {TinyEpisode("demo_0", 30, 6, 8, 12, 0), TinyEpisode("demo_1", 25, 6, 8, 7, 1),
                              TinyEpisode("demo_2", 20, 6, 8, -1, 2)};
  auto store = Store(eps);
  auto draw = [&](const std::string& style, const std::string& source) {
    SamplerConfig c = Config(3, 1, 200);
    c.goal_style = style;
    c.goal_source = source;
    c.goal_n = 4;
    return WindowSampler(c, {store}).Draw(Split::kTrain, 1);
  };
  const int64_t lengths[] = {30, 25, 20}, firsts[] = {12, 7, -1};
  for (const auto& r : draw("first-success", "other")) {
    ASSERT_NE(r.goal_traj, r.traj);
    ASSERT_EQ(r.goal_step, firsts[r.goal_traj] >= 0 ? firsts[r.goal_traj] : lengths[r.goal_traj] - 1);
  }
  for (const auto& r : draw("first-success", "same")) ASSERT_EQ(r.goal_traj, r.traj);
  for (const auto& r : draw("random-success", "other")) {
    if (firsts[r.goal_traj] >= 0)
      ASSERT_GE(r.goal_step, firsts[r.goal_traj]);
    else
      ASSERT_EQ(r.goal_step, lengths[r.goal_traj] - 1);
  }
  for (const auto& r : draw("random-last", "other")) {
    ASSERT_GE(r.goal_step, lengths[r.goal_traj] - 4);
    ASSERT_LT(r.goal_step, lengths[r.goal_traj]);
  }
  for (const auto& r : draw("random-next", "same")) {
    ASSERT_EQ(r.goal_traj, r.traj);
    ASSERT_TRUE(r.goal_step == lengths[r.traj] - 1 || (r.goal_step > r.end && r.goal_step <= r.end + 4));
  }
  // the goal image is that frame; blank goals are zeros
  SamplerConfig c = Config(3, 1, 16);
  WindowSampler s(c, {store});
  const SampledBatch sb = s.Sample(Split::kTrain, 2);
  for (int i = 0; i < 16; ++i) {
    const auto& r = sb.windows[i];
    EXPECT_EQ(sb.batch.goal.at("corner")[i][1][3][4].item<uint8_t>(), Pixel(r.goal_step, 3, 4, 1, r.goal_traj));
    EXPECT_EQ(sb.has_goal[i].item<float>(), 1.f);
  }
  c.goal_style = "blank";
  const SampledBatch blank = WindowSampler(c, {store}).Sample(Split::kTrain, 2);
  EXPECT_EQ(blank.batch.goal.at("corner").sum().item<int64_t>(), 0);
  EXPECT_EQ(blank.has_goal.sum().item<float>(), 0.f);
}

TEST(Sampler, ModalitiesAndMixtureWeights) {
  auto video = Store({TinyEpisode("demo_0", 10, 6, 8, 3, 0), TinyEpisode("demo_1", 10, 6, 8, 3, 1)}, "video");
  auto play = Store({TinyEpisode("demo_0", 10, 6, 8, 3, 5)}, "visuomotor", "door-lock");
  SamplerConfig c = Config(3, 1, 400);
  DatasetConfig a, b;
  a.path = "v";
  a.weight = 3;
  b.path = "p";
  b.weight = 1;
  c.datasets = {a, b};
  // weights come from each store's own config; rebuild the stores with them
  DatasetConfig va = a, pb = b;
  va.modality = "video";
  pb.modality = "visuomotor";
  auto v2 = TrajectoryStore::FromEpisodes(
      {TinyEpisode("demo_0", 10, 6, 8, 3, 0), TinyEpisode("demo_1", 10, 6, 8, 3, 1)}, va, "reach");
  auto p2 = TrajectoryStore::FromEpisodes({TinyEpisode("demo_0", 10, 6, 8, 3, 5)}, pb, "door-lock");
  WindowSampler s(c, {v2, p2});
  double video_share = 0;
  for (uint64_t i = 1; i <= 5; ++i)
    video_share += (1.0 - s.Sample(Split::kTrain, i).dataset.to(torch::kFloat32).mean().item<double>()) / 5;
  EXPECT_NEAR(video_share, 0.75, 0.03);  // 2000 draws: std 0.01
  const SampledBatch sb = s.Sample(Split::kTrain, 0);
  for (int i = 0; i < 400; ++i) {
    const bool is_video = sb.dataset[i].item<int64_t>() == 0;
    ASSERT_EQ(sb.has_actions[i].item<float>(), is_video ? 0.f : 1.f);
    ASSERT_EQ(sb.has_proprio[i].item<float>(), is_video ? 0.f : 1.f);
    ASSERT_EQ(sb.has_goal[i].item<float>(), is_video ? 1.f : 0.f);  // play data has no task: blank goal
    if (is_video) {
      ASSERT_EQ(sb.batch.actions[i].abs().sum().item<float>(), 0.f);
    }
  }
  // a video-only sampler has no action or proprio tensors at all
  WindowSampler vs(Config(3, 1, 8), {video});
  const SampledBatch vb = vs.Sample(Split::kTrain, 0);
  EXPECT_FALSE(vb.batch.actions.defined());
  EXPECT_FALSE(vb.batch.proprio.defined());
  (void)play;
}

TEST(Sampler, ReturnsToGoAreRewardSuffixSumsOverTheScale) {
  std::vector<Episode> eps{TinyEpisode("demo_0", 3, 6, 8, 1, 0), TinyEpisode("demo_1", 9, 6, 8, 5, 1)};
  for (auto& e : eps)
    for (size_t t = 0; t < e.rewards.size(); ++t) e.rewards[t] = 0.5 * t + e.name.back() - '0';  // 0.5 t + traj
  auto store = Store(eps);
  SamplerConfig c = Config(4, 1, 32);
  EXPECT_FALSE(WindowSampler(c, {store}).Sample(Split::kTrain, 0).batch.returns.defined());  // only when asked
  c.return_scale = 4;
  WindowSampler s(c, {store});
  s.FillReturns();
  const SampledBatch sb = s.Sample(Split::kTrain, 0);
  ASSERT_EQ(sb.batch.returns.sizes(), (std::vector<int64_t>{32, 5, 1}));
  bool saw_padding = false;
  for (int i = 0; i < 32; ++i) {
    const WindowRef& r = sb.windows[i];
    const auto& rewards = eps[r.traj].rewards;
    for (int k = 0; k < 5; ++k) {
      const int64_t step = r.end - 4 + k;
      double want = 0;  // padding
      if (step >= 0)
        for (size_t t = step; t < rewards.size(); ++t) want += rewards[t];
      saw_padding |= step < 0;
      EXPECT_NEAR(sb.batch.returns[i][k][0].item<float>(), want / 4, 1e-5) << i << " " << k;
    }
  }
  EXPECT_TRUE(saw_padding);
  // a trajectory without rewards cannot give returns
  eps[1].rewards.clear();
  WindowSampler no_rewards(c, {Store(eps)});
  EXPECT_THROW(no_rewards.FillReturns(), UserError);
  c.return_scale = 0;
  EXPECT_THROW(c.Validate("data"), UserError);
}

// The reference's convention (util/data.py discount_cumsum with reward_type sparse): rewards
// 0 on success steps and -1 before, R_t = r_t + g R_{t+1}, and the absorbing tail
// (success at the end ? max : min) / (1 - g) added at the last step; by hand with g = 0.9
TEST(Sampler, DiscountedSparseReturnsToGoMatchAHandComputation) {
  // demo_0 succeeds from step 2 on, demo_1 never (its tail is -1 / 0.1 = -10)
  std::vector<Episode> eps{TinyEpisode("demo_0", 4, 6, 8, 2, 0), TinyEpisode("demo_1", 3, 6, 8, -1, 1)};
  auto store = Store(eps);
  SamplerConfig c = Config(2, 0, 16);
  c.reward_type = "sparse";
  c.return_discount = 0.9;
  c.return_scale = 2;
  WindowSampler s(c, {store});
  s.FillReturns();
  const std::vector<std::vector<double>> want{{-1.9, -1, 0, 0}, {-10.81, -10.9, -11}};
  for (int t = 0; t < 2; ++t) {
    const auto& got = s.ReturnsToGo(0, t);
    ASSERT_EQ(got.size(), want[t].size());
    for (size_t k = 0; k < got.size(); ++k) EXPECT_NEAR(got[k], want[t][k], 1e-12) << t << " " << k;
  }
  // the batches carry them over return_scale
  const SampledBatch sb = s.Sample(Split::kTrain, 0);
  for (int i = 0; i < 16; ++i) {
    const WindowRef& r = sb.windows[i];
    EXPECT_NEAR(sb.batch.returns[i][1][0].item<float>(), want[r.traj][r.end] / 2, 1e-6) << i;
    if (r.end >= 1) {
      EXPECT_NEAR(sb.batch.returns[i][0][0].item<float>(), want[r.traj][r.end - 1] / 2, 1e-6) << i;
    }
  }
  // native rewards (1 on success steps) with g = 0.5: the tail's bounds are the set's, 0 and 1
  c.reward_type = "native";
  c.return_discount = 0.5;
  WindowSampler n(c, {store});
  n.FillReturns();
  const std::vector<double> want0{0.625, 1.25, 2.5, 3};  // R_3 = 1 + 1 / 0.5
  for (size_t k = 0; k < 4; ++k) EXPECT_NEAR(n.ReturnsToGo(0, 0)[k], want0[k], 1e-12) << k;
  for (double v : n.ReturnsToGo(0, 1)) EXPECT_EQ(v, 0.0);  // failed: tail 0 / 0.5
  // the default stays the DT's undiscounted suffix sum
  c.return_discount = 1;
  WindowSampler u(c, {store});
  u.FillReturns();
  EXPECT_EQ(u.ReturnsToGo(0, 0), (std::vector<double>{2, 2, 2, 1}));
  // sparse reads the success flags: data without them is an error naming the trajectory
  for (auto& e : eps) e.successes.clear();
  c.reward_type = "sparse";
  WindowSampler no_flags(c, {Store(eps)});
  try {
    no_flags.FillReturns();
    ADD_FAILURE() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("demo_0 has no per-step 'successes' flags"), std::string::npos) << e.what();
  }
  c.return_discount = 0;
  EXPECT_THROW(c.Validate("data"), UserError);
  c.return_discount = 1;
  c.reward_type = "dense";
  EXPECT_THROW(c.Validate("data"), UserError);
}

TEST(Sampler, SeededSplitCapsAndDeterminism) {
  std::vector<Episode> eps;
  for (int i = 0; i < 10; ++i) eps.push_back(TinyEpisode("demo_" + std::to_string(i), 5 + i, 6, 8, 2, i));
  DatasetConfig dc;
  dc.path = "x";
  dc.max_per_task = 4;
  auto store = TrajectoryStore::FromEpisodes(eps, dc, "reach");
  SamplerConfig c = Config(2, 1, 32);
  c.valid_fraction = 0.2;
  WindowSampler s(c, {store});
  const auto& train = s.Indices(Split::kTrain, 0);
  const auto& valid = s.Indices(Split::kValid, 0);
  EXPECT_EQ(valid.size(), 2u);
  EXPECT_EQ(train.size(), 4u);  // 8 after the split, capped to 4
  for (int v : valid) EXPECT_EQ(std::count(train.begin(), train.end(), v), 0);
  WindowSampler again(c, {store});
  EXPECT_EQ(again.Indices(Split::kValid, 0), valid);
  c.seed = 4;
  EXPECT_NE(WindowSampler(c, {store}).Indices(Split::kValid, 0), valid);
  for (const auto& r : s.Draw(Split::kValid, 0)) EXPECT_TRUE(std::count(valid.begin(), valid.end(), r.traj));
  // the same batch index gives the same batch; loaders agree whatever their thread count
  auto shared =
      std::make_shared<WindowSampler>(Config(2, 1, 8), std::vector<std::shared_ptr<const TrajectoryStore>>{store});
  std::vector<torch::Tensor> ref;
  for (uint64_t i = 0; i < 5; ++i) ref.push_back(shared->Sample(Split::kTrain, i).batch.obs.at("corner"));
  EXPECT_FALSE(torch::equal(ref[0], ref[1]));
  for (int threads : {0, 1, 3}) {
    BatchLoader loader(shared, Split::kTrain, threads, 2);
    for (uint64_t i = 0; i < 5; ++i)
      EXPECT_TRUE(torch::equal(loader.Next().batch.obs.at("corner"), ref[i])) << threads << " " << i;
  }
}

// Data-parallel shards: rank r of N gets rows [rB/N, (r+1)B/N) of the batch one process draws,
// through Sample and through loaders; a batch that does not split evenly is refused.
TEST(Sampler, ShardsOfABatchAreItsRowsInRankOrder) {
  std::vector<Episode> eps;
  for (int i = 0; i < 6; ++i) eps.push_back(TinyEpisode("demo_" + std::to_string(i), 5 + i, 6, 8, 2, i));
  auto s =
      std::make_shared<WindowSampler>(Config(3, 1, 8), std::vector<std::shared_ptr<const TrajectoryStore>>{Store(eps)});
  for (uint64_t i : {0, 7}) {
    const auto whole = s->Sample(Split::kTrain, i);
    for (int n : {2, 4}) {
      std::vector<torch::Tensor> obs, mask, actions;
      for (int r = 0; r < n; ++r) {
        BatchLoader loader(s, Split::kTrain, r % 2, 2, i, Shard{r, n});
        const auto part = loader.Next();
        EXPECT_EQ(part.batch.batch_size(), 8 / n);
        EXPECT_EQ(part.windows.front().end, whole.windows.at(r * 8 / n).end);
        obs.push_back(part.batch.obs.at("corner"));
        mask.push_back(part.batch.mask);
        actions.push_back(part.batch.actions);
      }
      EXPECT_TRUE(torch::equal(torch::cat(obs), whole.batch.obs.at("corner"))) << n;
      EXPECT_TRUE(torch::equal(torch::cat(mask), whole.batch.mask)) << n;
      EXPECT_TRUE(torch::equal(torch::cat(actions), whole.batch.actions)) << n;
    }
  }
  try {
    s->Sample(Split::kTrain, 0, Shard{0, 3});
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("data.batch_size 8 cannot be split into 3 equal shards"), std::string::npos)
        << e.what();
  }
}

// split: train puts every trajectory of a dataset in training whatever valid_fraction says
// (FT on all target demos), split: valid holds a whole dataset out (separate validation
// episodes); a training batch never draws from a validation-only dataset and vice versa.
TEST(Sampler, TrainAndValidSplitsUseWholeDatasets) {
  std::vector<Episode> a, b;
  for (int i = 0; i < 10; ++i) a.push_back(TinyEpisode("demo_" + std::to_string(i), 5 + i, 6, 8, 2, i));
  for (int i = 0; i < 3; ++i) b.push_back(TinyEpisode("demo_" + std::to_string(i), 6, 6, 8, 2, 100 + i));
  DatasetConfig train_dc, valid_dc;
  train_dc.path = "train";
  train_dc.split = "train";
  valid_dc.path = "valid";
  valid_dc.split = "valid";
  SamplerConfig c = Config(2, 1, 16);
  c.valid_fraction = 0.5;  // ignored by both splits
  WindowSampler s(
      c, {TrajectoryStore::FromEpisodes(a, train_dc, "reach"), TrajectoryStore::FromEpisodes(b, valid_dc, "reach")});
  EXPECT_EQ(s.Indices(Split::kTrain, 0).size(), 10u);
  EXPECT_TRUE(s.Indices(Split::kValid, 0).empty());
  EXPECT_TRUE(s.Indices(Split::kTrain, 1).empty());
  EXPECT_EQ(s.Indices(Split::kValid, 1).size(), 3u);
  for (uint64_t i = 0; i < 4; ++i) {
    for (const auto& r : s.Draw(Split::kTrain, i)) EXPECT_EQ(r.dataset, 0);
    for (const auto& r : s.Draw(Split::kValid, i)) EXPECT_EQ(r.dataset, 1);
  }
  // the same dataset with the seeded split would have held half of it out
  train_dc.split = "seeded";
  WindowSampler seeded(c, {TrajectoryStore::FromEpisodes(a, train_dc, "reach")});
  EXPECT_EQ(seeded.Indices(Split::kTrain, 0).size(), 5u);
}

TEST(Sampler, LazyHdf5ReadsMatchInMemoryAndUseLessMemory) {
  TempDir dir;
  {
    WriterOptions o;
    o.env_args = R"({"env_name": "push", "type": 100, "env_kwargs": {}})";
    RobomimicWriter w(dir / "push.hdf5", o);
    for (int i = 0; i < 4; ++i) w.Add(TinyEpisode("demo_" + std::to_string(i), 12 + 3 * i, 6, 8, 4, i));
    w.Finish(SplitMasks({"demo_0", "demo_1", "demo_2", "demo_3"}, 0.25, 0));
  }
  DatasetConfig dc;
  dc.path = dir.path();  // a directory of per-task files
  auto mem = TrajectoryStore::Load(dc);
  dc.lazy = true;
  auto lazy = TrajectoryStore::Load(dc);
  EXPECT_EQ(mem->traj(0).task, "push");  // from env_args
  EXPECT_EQ(mem->total_frames(), 12 + 15 + 18 + 21);
  EXPECT_EQ(mem->ResidentBytes() - lazy->ResidentBytes(), mem->total_frames() * 6 * 8 * 3);
  SamplerConfig c = Config(5, 1, 16);
  c.threads = 2;
  const SampledBatch a = WindowSampler(c, {mem}).Sample(Split::kTrain, 7);
  const SampledBatch b = WindowSampler(c, {lazy}).Sample(Split::kTrain, 7);
  EXPECT_TRUE(torch::equal(a.batch.obs.at("corner"), b.batch.obs.at("corner")));
  EXPECT_TRUE(torch::equal(a.batch.goal.at("corner"), b.batch.goal.at("corner")));
  EXPECT_TRUE(torch::equal(a.batch.actions, b.batch.actions));
  // the file's own masks
  dc.split = "file";
  auto fs = TrajectoryStore::Load(dc);
  WindowSampler s(c, {fs});
  EXPECT_EQ(s.Indices(Split::kTrain, 0).size(), 3u);
  EXPECT_EQ(s.Indices(Split::kValid, 0).size(), 1u);
}

const char* kMwWrite = R"PY(
import sys, json, h5py, numpy as np
f = h5py.File(sys.argv[1], "w")
f.attrs["metadata"] = json.dumps({"task": "door-lock", "camera": "corner", "image_format": "bgr"})
for i, n in enumerate([6, 9]):
    g = f.create_group("traj_%d" % i)
    rgb = np.zeros((n, 4, 5, 3), dtype=np.uint8)
    rgb[..., 0] = 200; rgb[..., 1] = np.arange(n)[:, None, None]; rgb[..., 2] = 10 + i
    g.create_dataset("observations", data=rgb[..., ::-1], compression="gzip")  # stored BGR
    g.create_dataset("proprio_states", data=np.arange(n * 8, dtype=np.float32).reshape(n, 8))
    g.create_dataset("full_states", data=np.zeros((n, 39)))
    g.create_dataset("actions", data=np.full((n, 4), 0.5, dtype=np.float32))
    g.create_dataset("rewards", data=np.zeros(n))
    g.create_dataset("terminals", data=np.arange(n) == n - 1)
    g.create_dataset("successes", data=np.arange(n) >= 3)
    g.create_dataset("infos/goal", data=np.ones((n, 3)))
f.close()
)PY";

TEST(Sampler, ReadsTheAuthorsMetaWorldLayout) {
  if (plex::testing::PythonWithH5py().empty()) GTEST_SKIP() << "/usr/bin/python3 with h5py not found";
  TempDir dir;
  const std::string path = dir / "door-lock-mw.hdf5";
  ASSERT_EQ(plex::testing::RunPython(dir, kMwWrite, path), 0) << plex::testing::ReadText(dir / "py.log");
  ASSERT_TRUE(IsMwLayout(path));
  MwLayoutReader r(path);
  EXPECT_EQ(r.size(), 2u);
  const Episode e = r.Read(1, true);
  EXPECT_EQ(e.length, 9);
  EXPECT_EQ(e.images.at("observations").data[0], 200);  // R after BGR -> RGB
  EXPECT_EQ(e.images.at("observations").data[2], 11);
  EXPECT_EQ(e.lowdim.at("proprio_states").dim, 8);
  EXPECT_EQ(e.states.dim, 39);
  EXPECT_EQ(e.lowdim.at("goal").dim, 3);
  EXPECT_EQ(e.dones.back(), 1);
  EXPECT_NE(r.Inspect().find("infos/goal  (6, 3)"), std::string::npos) << r.Inspect();
  DatasetConfig dc;
  dc.path = path;
  for (bool lazy : {false, true}) {
    dc.lazy = lazy;
    auto store = TrajectoryStore::Load(dc);
    EXPECT_EQ(store->traj(0).task, "door-lock");  // from the metadata attribute
    EXPECT_EQ(store->cameras(), std::vector<std::string>{"corner"});
    EXPECT_EQ(store->proprio_dim(), 8);
    EXPECT_EQ(store->traj(1).success_steps.front(), 3);
    SamplerConfig c = Config(3, 1, 8);
    const auto b = WindowSampler(c, {store}).Sample(Split::kTrain, 0);
    const auto& r0 = b.windows[0];
    EXPECT_EQ(b.batch.obs.at("corner")[0][3][0][1][1].item<uint8_t>(), 200);  // channel 0 = R
    EXPECT_EQ(b.batch.obs.at("corner")[0][3][1][1][1].item<uint8_t>(), r0.end);
    EXPECT_EQ(b.batch.obs.at("corner")[0][3][2][1][1].item<uint8_t>(), 10 + r0.traj);
  }
}

TEST(Sampler, ConfigIsStrict) {
  TempDir dir;
  std::ofstream(dir / "d.yaml") << "data:\n  context: 10\n  goal_style: random-last\n  datasets:\n    - {path: a.hdf5, "
                                   "modality: video, wieght: 2}\n";
  try {
    LoadSamplerConfig(dir / "d.yaml");
    FAIL();
  } catch (const plex::UserError& e) {
    EXPECT_NE(std::string(e.what()).find("wieght"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "e.yaml") << "data:\n  context: 10\n  goal_style: random-last\n  goal_n: 5\n  datasets:\n    - "
                                   "{path: a.hdf5, modality: video, weight: 2}\n";
  const SamplerConfig c = LoadSamplerConfig(dir / "e.yaml");
  EXPECT_EQ(c.context, 10);
  EXPECT_EQ(c.goal_n, 5);
  EXPECT_EQ(c.datasets.at(0).weight, 2);
  std::ofstream(dir / "f.yaml") << "data:\n  goal_style: last\n";
  EXPECT_THROW(LoadSamplerConfig(dir / "f.yaml"), plex::UserError);
}

}  // namespace
}  // namespace plex::datasets
