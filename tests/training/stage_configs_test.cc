// The one-per-stage run configs shipped in experiments/train load strictly, name their own stage,
// chain EX -> PL -> FT through train.init, and carry the model of experiments/configs/metaworld_cpu.yaml.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "plex/core/config.h"
#include "plex/training/config.h"

namespace plex::training {
namespace {

namespace fs = std::filesystem;

const fs::path kSource = PLEX_SOURCE_DIR;

TEST(StageConfigs, EachShippedStageConfigLoadsAndChains) {
  const auto cpu_model = models::LoadModelConfig((kSource / "experiments/configs/metaworld_cpu.yaml").string());
  const std::map<std::string, std::string> init = {
      {"ex", ""}, {"pl", "runs/ex/checkpoints/best"}, {"ft", "runs/pl/checkpoints/best"}, {"bc", ""}};
  for (const auto& [stage, from] : init) {
    SCOPED_TRACE(stage);
    RunConfig c;
    ASSERT_NO_THROW(c = LoadRunConfig((kSource / "experiments/train" / (stage + ".yaml")).string(), {}));
    EXPECT_EQ(c.train.stage, stage);
    EXPECT_EQ(c.train.init, from);
    EXPECT_EQ(ToYaml(c.model), ToYaml(cpu_model));  // one model, as the README's sequence needs
    EXPECT_FALSE(c.data.datasets.empty());
  }
}

}  // namespace
}  // namespace plex::training
