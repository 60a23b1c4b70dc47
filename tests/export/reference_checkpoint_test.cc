// plex import-reference / export-reference as library calls, on the layouts the end-to-end
// Python test (reference_roundtrip.py, one camera, the paper's Meta-World instance) does not
// reach: two cameras with proprio unmasked (the Robosuite instance), the Decision
// Transformer, and absolute positions. Export then import gives every weight back exactly.
#include "plex/export/reference_checkpoint.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "plex/checkpoint/checkpoint.h"
#include "plex/core/config.h"
#include "plex/core/error.h"
#include "plex/models/reference_interop.h"
#include "plex/models/registry.h"
#include "tests/temp_dir.h"
#include "tests/tiny_configs.h"

namespace plex::exporting {
namespace {

namespace fs = std::filesystem;
using models::ModelConfig;

ModelConfig Tiny(const std::string& kind, const std::string& position, std::vector<std::string> cameras) {
  ModelConfig c;
  c.kind = kind;
  plex::testing::UseTinyExperimentModel(&c, cameras.front());
  plex::testing::UseTinyImages(&c.obs, cameras);
  c.proprio_dim = 3;
  c.action_dim = 2;
  c.masked = {"action"};  // proprio unmasked, as in the paper's Robosuite instance
  c.planner.position = c.executor.position = position;
  if (kind == "dt") c.action_head.hidden_layers = 0;
  c.Validate("test");
  return c;
}

// The reference's Decision Transformer in its full-state mode (the only one it has).
ModelConfig TinyFullStateDt() {
  ModelConfig c = Tiny("dt", "global", {"corner"});
  c.obs.kind = "lowdim";
  c.obs.lowdim_dim = 10;
  c.proprio_dim = 0;
  c.Validate("test");
  return c;
}

void ExpectRoundTrip(const ModelConfig& c, bool strict) {
  plex::testing::TempDir dir;
  models::Policy original = models::MakePolicy(c);
  {  // make every value distinct from a fresh init, so a weight left behind is seen
    torch::NoGradGuard g;
    for (auto& p : original->parameters()) p.add_(torch::randn(p.sizes()));
  }
  checkpoint::SavePolicyCheckpoint(*original, {}, dir / "trained");
  const auto exported = ExportReferenceStateDict(dir / "trained", dir / "sd.pt", strict);
  EXPECT_GT(exported.aliases, 0u);  // context_encoder.* (and VisualCore's backbone/pool)
  const models::TensorMap sd = models::LoadTensorDict(dir / "sd.pt");
  if (c.obs.kind == "image")
    for (const auto& cam : c.obs.image.cameras) {
      const std::string base = "obs_nets." + cam + "_image.";
      EXPECT_TRUE(sd.count("context_encoder." + base + "nets.3.weight")) << cam;
      EXPECT_TRUE(sd.count("image_encoder." + base + "pool.pos_x")) << cam;
      EXPECT_TRUE(sd.count("context_encoder." + base + "backbone.nets.0.weight")) << cam;
    }
  else
    EXPECT_TRUE(torch::equal(sd.at("context_encoder.weight"), sd.at("state_encoder.weight")));
  const auto imported = ImportReferenceCheckpoint(dir / "sd.pt", c, dir / "imported");
  EXPECT_EQ(imported.aliases, exported.aliases);
  models::Policy back = checkpoint::LoadPolicy(dir / "imported");
  auto want = original->named_parameters();
  for (const auto& p : back->named_parameters()) EXPECT_TRUE(torch::equal(p.value(), *want.find(p.key()))) << p.key();
  // export of the import gives the same file content
  ExportReferenceStateDict(dir / "imported", dir / "sd2.pt", strict);
  const models::TensorMap sd2 = models::LoadTensorDict(dir / "sd2.pt");
  ASSERT_EQ(sd2.size(), sd.size());
  for (const auto& [k, t] : sd) EXPECT_TRUE(torch::equal(sd2.at(k), t)) << k;
}

TEST(ReferenceCheckpoint, PlexTwoCamerasProprioRelativeStrict) {
  ExpectRoundTrip(Tiny("plex", "relative", {"agentview", "robot0_eye_in_hand"}), true);
}
TEST(ReferenceCheckpoint, PlexAbsolute) { ExpectRoundTrip(Tiny("plex", "absolute", {"corner"}), false); }
TEST(ReferenceCheckpoint, DecisionTransformerFullState) { ExpectRoundTrip(TinyFullStateDt(), false); }

std::string ExportError(const ModelConfig& c, bool strict) {
  plex::testing::TempDir dir;
  checkpoint::SavePolicyCheckpoint(*models::MakePolicy(c), {}, dir / "ck");
  try {
    ExportReferenceStateDict(dir / "ck", dir / "sd.pt", strict);
  } catch (const UserError& e) {
    EXPECT_FALSE(fs::exists(dir / "sd.pt"));
    return e.what();
  }
  return "";
}

TEST(ReferenceCheckpoint, LayoutsTheReferenceLacksAreRefused) {
  // --strict knows the reference-only tensors of kind plex only
  EXPECT_NE(ExportError(TinyFullStateDt(), true).find("kind plex only"), std::string::npos);
  // an image DT's encoder has no reference name: refused, never written without it
  EXPECT_NE(ExportError(Tiny("dt", "global", {"corner"}), false).find("parameter 'obs_encoder.cameras.corner."),
            std::string::npos);
  ModelConfig bc = Tiny("plex", "relative", {"corner"});
  bc.kind = "mlp_bc";
  bc.mlp_hidden = {8};
  EXPECT_NE(ExportError(bc, false).find("has no counterpart"), std::string::npos);
}

// The config read off an exported file equals the one that made it, in every setting the
// shapes decide; the camera order (not alphabetical here) comes from the file's key order.
TEST(ReferenceCheckpoint, ConfigDerivedFromShapes) {
  ModelConfig c = Tiny("plex", "relative", {"robot0_eye_in_hand", "agentview"});
  c.obs.image.trunk = "resnet18";  // the only trunk the reference has
  c.obs.image.image_size = 44;
  c.obs.image.crop_size = 40;
  c.executor.layers = 2;
  c.executor.heads = 4;
  c.Validate("test");
  plex::testing::TempDir dir;
  checkpoint::SavePolicyCheckpoint(*models::MakePolicy(c), {}, dir / "ck");
  ExportReferenceStateDict(dir / "ck", dir / "sd.pt", /*strict=*/true);  // with the causal masks (K)
  const models::TensorDictFile file = models::ReadTensorDictFile(dir / "sd.pt");
  ModelConfig base;  // what the shapes cannot tell
  base.obs.image.image_size = 44;
  base.obs.image.crop_size = 40;
  base.obs.image.light_channels = c.obs.image.light_channels;
  base.masked = c.masked;
  std::vector<std::string> notes;
  const ModelConfig derived = models::DeriveReferenceConfig(models::ResolveReferenceAliases(file.tensors, "sd.pt"),
                                                            file.order, base, "sd.pt", &notes);
  EXPECT_EQ(ToYaml(derived), ToYaml(c));
  EXPECT_FALSE(notes.empty());
  // a light trunk has no reference layout: refused by name
  const ModelConfig light = Tiny("plex", "relative", {"corner"});
  checkpoint::SavePolicyCheckpoint(*models::MakePolicy(light), {}, dir / "light");
  ExportReferenceStateDict(dir / "light", dir / "light.pt", false);
  const models::TensorDictFile lf = models::ReadTensorDictFile(dir / "light.pt");
  EXPECT_THROW(models::DeriveReferenceConfig(lf.tensors, lf.order, base, "light.pt", &notes), UserError);
}

TEST(ReferenceCheckpoint, WrongModelConfigIsNamedAndWritesNothing) {
  plex::testing::TempDir dir;
  const ModelConfig c = Tiny("plex", "relative", {"corner"});
  checkpoint::SavePolicyCheckpoint(*models::MakePolicy(c), {}, dir / "ck");
  ExportReferenceStateDict(dir / "ck", dir / "sd.pt", false);
  ModelConfig other = c;
  other.hidden = 32;
  EXPECT_THROW(ImportReferenceCheckpoint(dir / "sd.pt", other, dir / "out"), UserError);
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace plex::exporting
