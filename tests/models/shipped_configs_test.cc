// Every model config shipped in experiments/configs loads strictly and builds; the BC-RNN
// baseline config has Robomimic's sizes.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "plex/models/freezing.h"
#include "plex/models/registry.h"

namespace plex::models {
namespace {

namespace fs = std::filesystem;

const fs::path kConfigs = fs::path(PLEX_SOURCE_DIR) / "experiments" / "configs";

TEST(ShippedConfigs, EveryModelConfigLoadsAndBuilds) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kConfigs)) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    ModelConfig c;
    ASSERT_NO_THROW(c = LoadModelConfig(e.path().string()));
    EXPECT_NO_THROW(MakePolicy(c));
    ++n;
  }
  EXPECT_GE(n, 6);  // the five PLEX / DT configs and bc_rnn_robosuite_paper.yaml
}

TEST(ShippedConfigs, BcRnnRobosuitePaperHasRobomimicsSizes) {
  auto c = LoadModelConfig((kConfigs / "bc_rnn_robosuite_paper.yaml").string());
  EXPECT_EQ(c.kind, "bc_rnn");
  EXPECT_EQ(c.obs.image.cameras, (std::vector<std::string>{"agentview", "robot0_eye_in_hand"}));
  EXPECT_EQ(c.rnn.horizon, 10);
  EXPECT_EQ(c.action_head.kind, "gmm");
  auto m = MakePolicy(c);
  std::map<std::string, int64_t> by;
  for (const auto& r : ReportParameters(*m).rows) by[r.name] = r.total;
  // two cameras x (ResNet-18 trunk 11,176,512 + spatial softmax 16,416 + Linear 64 4,160)
  EXPECT_EQ(by["obs_encoder"], 2 * (11176512 + 16416 + 4160));
  // LSTM input 2 x 64 + 9 proprio: 4*1000*(137 + 1000 + 2) + 4*1000*(1000 + 1000 + 2)
  EXPECT_EQ(m->named_parameters()["rnn.weight_ih_l0"].sizes(), torch::IntArrayRef({4000, 137}));
  EXPECT_EQ(by["rnn"], 4556000 + 8008000);
  // GMM: 5 modes x (7 means + 7 scales + 1 logit) from the 1000-wide LSTM output
  EXPECT_EQ(by["action_head"], 1000 * 75 + 75);
  EXPECT_EQ(by.size(), 3u);
}

}  // namespace
}  // namespace plex::models
