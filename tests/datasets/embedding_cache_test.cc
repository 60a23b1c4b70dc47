// Embedding cache: computed once, reloaded by key, invalidated by any weight change, and
// planner batches built from it carry exactly the frozen encoder's features.
#include <gtest/gtest.h>

#include <filesystem>

#include "datasets/sampling/embedding_cache.h"
#include "datasets/sampling/sampler.h"
#include "tests/datasets/test_util.h"
#include "tests/tiny_configs.h"

namespace plex::datasets {
namespace {

using plex::testing::TempDir;
using plex::testing::TinyEpisode;

models::ObsEncoder TinyEncoder() {
  models::ObsEncoderConfig c;
  plex::testing::UseTinyImages(&c, {"corner"});
  torch::manual_seed(0);
  return models::ObsEncoder(c, /*seed=*/0);
}

TEST(EmbeddingCache, BuildsOnceReloadsAndFeedsPlannerBatches) {
  TempDir dir;
  DatasetConfig dc;
  dc.path = "(memory)";
  dc.modality = "video";
  auto store = TrajectoryStore::FromEpisodes(
      {TinyEpisode("demo_0", 9, 16, 16, 4, 0), TinyEpisode("demo_1", 14, 16, 16, 6, 1)}, dc, "reach");
  auto enc = TinyEncoder();
  enc->train();  // the cache switches to eval (centre crop) and back
  bool built = false;
  auto table = LoadOrBuildEmbeddings(enc, *store, dir.path(), /*batch_frames=*/4, &built);
  EXPECT_TRUE(built);
  EXPECT_TRUE(enc->is_training());
  ASSERT_EQ(table->dim, 8);
  ASSERT_EQ(table->traj.size(), 2u);
  ASSERT_EQ(table->traj[1].size(), 14u * 8);
  EXPECT_TRUE(std::filesystem::exists(table->path));

  // the features are the eval-mode encoder's output on each frame
  enc->eval();
  torch::NoGradGuard ng;
  const auto& fr = store->traj(1).frames[0];
  torch::Tensor img =
      torch::from_blob(const_cast<uint8_t*>(fr.data()), {14, 16, 16, 3}, torch::kUInt8).permute({0, 3, 1, 2});
  torch::Tensor want = enc->forward({{"corner", img.contiguous()}});  // [14, 8]
  torch::Tensor got = torch::from_blob(const_cast<float*>(table->traj[1].data()), {14, 8}, torch::kFloat32);
  EXPECT_TRUE(torch::allclose(got, want, 1e-5, 1e-6));

  auto again = LoadOrBuildEmbeddings(enc, *store, dir.path(), 4, &built);
  EXPECT_FALSE(built);
  EXPECT_EQ(again->key, table->key);
  EXPECT_EQ(again->traj, table->traj);
  EXPECT_EQ(again->blank, table->blank);

  // any weight change is a new key
  auto other = TinyEncoder();
  other->named_parameters()[0].value().data().add_(0.01);
  auto changed = LoadOrBuildEmbeddings(other, *store, dir.path(), 4, &built);
  EXPECT_TRUE(built);
  EXPECT_NE(changed->key, table->key);

  // planner batches from the cache: no images, features per step, goal features
  SamplerConfig c;
  c.context = 4;
  c.lookahead = 1;
  c.batch_size = 8;
  c.valid_fraction = 0;
  WindowSampler s(c, {store});
  const SampledBatch images = s.Sample(Split::kTrain, 3);
  s.UseEmbeddings({table});
  const SampledBatch feats = s.Sample(Split::kTrain, 3);
  ASSERT_EQ(feats.batch.obs.count("corner"), 0u);
  const torch::Tensor f = feats.batch.obs.at(kFeaturesKey);
  ASSERT_EQ(f.sizes(), (std::vector<int64_t>{8, 5, 8}));
  ASSERT_EQ(feats.batch.goal.at(kFeaturesKey).sizes(), (std::vector<int64_t>{8, 8}));
  EXPECT_TRUE(torch::equal(feats.batch.mask, images.batch.mask));
  // same windows: encoding the image batch gives the cached features on real steps
  const auto& ib = images.batch.obs.at("corner");  // [8,5,3,16,16]
  torch::Tensor enc_all = enc->forward({{"corner", ib.reshape({40, 3, 16, 16})}}).reshape({8, 5, 8});
  torch::Tensor m = images.batch.mask.unsqueeze(-1);
  EXPECT_TRUE(torch::allclose(f, enc_all * m, 1e-5, 1e-6));
  EXPECT_EQ((f * (1 - m)).abs().sum().item<float>(), 0.f);
  torch::Tensor enc_goal = enc->forward({{"corner", images.batch.goal.at("corner")}});
  EXPECT_TRUE(torch::allclose(feats.batch.goal.at(kFeaturesKey), enc_goal, 1e-5, 1e-6));
}

}  // namespace
}  // namespace plex::datasets
