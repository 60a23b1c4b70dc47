// Sampler batches are what the models consume: PLEX trains on them at every stage (EX on
// visuomotor play data, PL on video demos, FT on full target demos) with finite losses.
#include <gtest/gtest.h>

#include "datasets/sampling/sampler.h"
#include "plex/models/policy.h"
#include "plex/models/registry.h"
#include "tests/datasets/test_util.h"
#include "tests/tiny_configs.h"

namespace plex::datasets {
namespace {

using plex::testing::TinyEpisode;

TEST(SamplerWithModel, PlexTrainsOnSampledBatchesAtEveryStage) {
  models::ModelConfig c;
  c.hidden = 16;
  c.proprio_dim = 3;
  c.action_dim = 2;
  c.masked = {};
  plex::testing::UseTinyImages(&c.obs, {"corner"});
  for (auto* t : {&c.planner, &c.executor}) {
    t->layers = 1;
    t->heads = 2;
    t->context = 4;
  }
  torch::manual_seed(0);
  auto policy = models::MakePolicy(c);
  std::vector<Episode> eps;
  for (int i = 0; i < 4; ++i) eps.push_back(TinyEpisode("demo_" + std::to_string(i), 9 + i, 16, 16, 5, i));
  SamplerConfig sc;
  sc.context = 4;
  sc.lookahead = 1;
  sc.batch_size = 3;
  sc.valid_fraction = 0;
  for (const auto& [modality, stage] :
       std::vector<std::pair<std::string, std::string>>{{"visuomotor", "ex"}, {"video", "pl"}, {"full", "ft"}}) {
    DatasetConfig dc;
    dc.path = "(memory)";
    dc.modality = modality;
    WindowSampler s(sc, {TrajectoryStore::FromEpisodes(eps, dc, "reach")});
    models::Batch b = s.Sample(Split::kTrain, 0).batch;
    if (modality == "video") {
      EXPECT_FALSE(b.actions.defined());  // PL needs no actions
    }
    policy->zero_grad();
    auto out = policy->Forward(b, models::StageLossWeights(stage));
    const auto total = out.losses.at("total");
    EXPECT_TRUE(torch::isfinite(total).item<bool>()) << stage;
    total.backward();
  }
}

}  // namespace
}  // namespace plex::datasets
