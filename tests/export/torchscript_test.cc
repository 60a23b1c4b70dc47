// TorchScript export (plex/export/torchscript.h): the saved and reloaded module returns the
// actions of PlexModelImpl::Act for every supported option, with dynamic B and T.
#include "plex/export/torchscript.h"

#include <gtest/gtest.h>
#include <torch/script.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "plex/checkpoint/checkpoint.h"
#include "plex/core/config.h"
#include "plex/core/error.h"
#include "plex/models/plex_model.h"
#include "plex/models/reference_interop.h"
#include "plex/models/registry.h"
#include "tests/datasets/test_util.h"
#include "tests/tiny_configs.h"

namespace plex::exporting {
namespace {

using models::Batch;
using models::ModelConfig;
namespace fs = std::filesystem;

struct Case {
  std::string name;
  std::string planner_position = "relative";
  std::string executor_position = "relative";
  std::vector<std::string> cameras{"corner"};
  bool mask_proprio = true;
  std::string trunk = "light";
  std::string head = "deterministic";
  int executor_context = 4;
  bool pos_on_predicted = true;
  bool float_images = false;
  std::string kind = "plex";
};

constexpr int64_t kContext = 4;

ModelConfig TinyPlex(const Case& k) {
  ModelConfig c;
  c.kind = k.kind;
  c.hidden = 16;
  plex::testing::UseTinyImages(&c.obs, k.cameras);
  c.obs.image.trunk = k.trunk;
  if (k.trunk == "resnet18") {  // a 2x2 feature map: at 1x1 the spatial softmax ignores the trunk
    c.obs.image.image_size = 44;
    c.obs.image.crop_size = 40;
  }
  c.proprio_dim = 3;
  c.action_dim = 2;
  c.masked = k.mask_proprio ? std::vector<std::string>{"proprio", "action"} : std::vector<std::string>{"action"};
  c.planner.position = k.planner_position;
  c.executor.position = k.executor_position;
  c.planner.context = kContext;
  c.executor.context = k.executor_context;
  for (auto* t : {&c.planner, &c.executor}) {
    t->layers = 2;
    t->heads = 2;
    t->max_timestep = 50;
  }
  c.pos_on_predicted = k.pos_on_predicted;
  c.action_head.kind = k.head;
  c.seed = 7;
  return c;
}

// A model whose every parameter and BatchNorm statistic is non-trivial (placeholders start
// at zero, LayerNorms at 1/0, running stats at 0/1), so a swapped or dropped tensor shows.
models::Policy RandomizedModel(const ModelConfig& c) {
  auto policy = models::MakePolicy(c);
  torch::NoGradGuard no_grad;
  for (auto& p : policy->parameters()) p.add_(torch::randn_like(p) * 0.2);
  for (auto& kv : policy->named_buffers()) {
    const std::string& n = kv.key();
    if (n.size() >= 12 && n.compare(n.size() - 12, 12, "running_mean") == 0) kv.value().normal_(0.0, 0.2);
    if (n.size() >= 11 && n.compare(n.size() - 11, 11, "running_var") == 0) kv.value().uniform_(0.5, 2.0);
  }
  policy->eval();
  return policy;
}

// B windows of T steps; row b has min(b, T-1) left-padded steps (zeros, mask 0, timestep 0)
Batch Window(const ModelConfig& c, int64_t B, int64_t T, bool float_images, int64_t seed) {
  torch::manual_seed(seed);
  const int64_t S = c.obs.image.image_size;
  Batch w;
  w.mask = torch::ones({B, T});
  w.timesteps = torch::zeros({B, T}, torch::kLong);
  for (int64_t b = 0; b < B; ++b) {
    const int64_t pad = std::min(b, T - 1);
    w.mask[b].narrow(0, 0, pad).zero_();
    w.timesteps[b].narrow(0, pad, T - pad).copy_(torch::arange(5 * b, 5 * b + T - pad));
  }
  auto real = w.mask.view({B, T, 1});
  for (const auto& cam : c.obs.image.cameras) {
    auto img = torch::randint(0, 256, {B, T, 3, S, S}, torch::kLong) * real.view({B, T, 1, 1, 1}).to(torch::kLong);
    w.obs[cam] = float_images ? img.to(torch::kFloat) : img.to(torch::kUInt8);
    w.goal[cam] = torch::randint(0, 256, {B, 3, S, S}, torch::kLong).to(torch::kUInt8);
  }
  w.proprio = torch::randn({B, T, c.proprio_dim}) * real;
  return w;
}

torch::Tensor RunExport(torch::jit::Module& m, const ModelConfig& c, const Batch& w, bool pass_unused = true) {
  c10::List<torch::Tensor> images, goal;
  for (const auto& cam : c.obs.image.cameras) {
    images.push_back(w.obs.at(cam));
    goal.push_back(w.goal.at(cam));
  }
  const bool proprio = c.proprio_dim > 0 && !c.IsMasked("proprio");
  const bool global = c.planner.position == "global" || (c.kind == "plex" && c.executor.position == "global");
  torch::Tensor empty = torch::empty({0});
  if (c.kind == "dt" && !pass_unused) goal = c10::List<torch::Tensor>();
  return m
      .forward({images, goal, proprio || pass_unused ? w.proprio : empty, w.mask,
                global || pass_unused ? w.timesteps : empty})
      .toTensor();
}

// The reloaded export of a randomized model returns Act's actions (atol 1e-5) for B in {1,3}
// and T in {1, K-1, K, K+2} with left-padded windows.
void ExpectParity(const Case& k) {
  SCOPED_TRACE("case " + k.name);
  torch::manual_seed(0);
  const ModelConfig c = TinyPlex(k);
  auto policy = RandomizedModel(c);
  plex::testing::TempDir dir;
  const std::string path = dir / "policy.pt";
  ExportTorchScript(*policy, path);
  ASSERT_TRUE(fs::exists(path));
  auto module = torch::jit::load(path);
  module.eval();

  torch::NoGradGuard no_grad;
  int64_t seed = 1;
  for (int64_t B : {1, 3}) {
    for (int64_t T : {int64_t{1}, kContext - 1, kContext, kContext + 2}) {
      SCOPED_TRACE("B=" + std::to_string(B) + " T=" + std::to_string(T));
      Batch w = Window(c, B, T, k.float_images, seed++);
      auto want = policy->Act(w);  // [B,a]
      // unused inputs (masked proprio, timesteps without global PE) may be empty tensors
      auto got = RunExport(module, c, w, /*pass_unused=*/T % 2 == 0);
      ASSERT_EQ(got.sizes(), want.sizes());
      EXPECT_TRUE(torch::allclose(got, want, /*rtol=*/0, /*atol=*/1e-5))
          << "max |diff| " << (got - want).abs().max().item<double>();
    }
  }
  // the comparison can fail: inverting the first camera's images, or a small change of its
  // weights, moves the actions well beyond the tolerance
  const std::string cam = c.obs.image.cameras[0];
  Batch w = Window(c, 3, kContext, k.float_images, 100);
  auto before = RunExport(module, c, w);
  Batch inverted = w;
  inverted.obs[cam] = (255 - w.obs.at(cam).to(torch::kLong)).to(w.obs.at(cam).dtype());
  const double image_effect = (RunExport(module, c, inverted) - before).abs().max().item<double>();
  policy->named_parameters()["obs_encoder.cameras." + cam + ".fc.bias"].add_(0.1);
  const double weight_effect = (policy->Act(w) - before).abs().max().item<double>();
  EXPECT_GT(image_effect, 10 * 1e-5);    // measured 9e-4 .. 0.2 over the cases
  EXPECT_GT(weight_effect, 100 * 1e-5);  // measured 2.6e-3 .. 0.2
}

TEST(ExportParity, RelativeOneCameraProprioMasked) { ExpectParity(Case{"relative"}); }

TEST(ExportParity, AbsoluteTwoCamerasProprio) {
  ExpectParity(Case{"absolute", "absolute", "absolute", {"corner", "side"}, /*mask_proprio=*/false});
}

TEST(ExportParity, GlobalProprioFloatImages) {
  Case k{"global", "global", "global", {"corner"}, /*mask_proprio=*/false};
  k.float_images = true;
  ExpectParity(k);
}

TEST(ExportParity, AbsoluteWithoutPositionOnPredicted) {
  Case k{"absolute", "absolute", "absolute"};
  k.pos_on_predicted = false;  // the reference's behaviour
  ExpectParity(k);
}

TEST(ExportParity, MixedPositionsFoldedExecutor) {
  Case k{"mixed", "relative", "global", {"corner", "side"}};
  k.executor_context = 2;  // K = 4 folds into two executor chunks
  ExpectParity(k);
}

TEST(ExportParity, ResNet18BatchNormGaussianHead) {
  Case k{"resnet", "relative", "absolute", {"corner"}, /*mask_proprio=*/false};
  k.trunk = "resnet18";
  k.head = "gaussian";
  ExpectParity(k);
}

TEST(ExportParity, DecisionTransformerRelativeTwoCameras) {
  Case k{"dt", "relative", "relative", {"corner", "side"}};
  k.kind = "dt";
  ExpectParity(k);
}

TEST(ExportParity, DecisionTransformerGlobalProprio) {
  Case k{"dt", "global", "relative", {"corner"}, /*mask_proprio=*/false};
  k.kind = "dt";
  k.float_images = true;
  ExpectParity(k);
}

TEST(ExportParity, DecisionTransformerAbsolute) {
  Case k{"dt", "absolute", "relative", {"corner"}, /*mask_proprio=*/false};
  k.kind = "dt";
  ExpectParity(k);
}

TEST(ExportTorchScript, ConfigAndMetaTravelInsideTheFile) {
  torch::manual_seed(0);
  Case k{"two", "absolute", "global", {"corner", "side"}, false};
  const ModelConfig c = TinyPlex(k);
  auto policy = RandomizedModel(c);
  plex::testing::TempDir dir;
  ExportTorchScript(*policy, dir / "policy.pt");
  torch::jit::ExtraFilesMap extra{{kConfigExtra, ""}, {kMetaExtra, ""}};
  torch::jit::load(dir / "policy.pt", torch::kCPU, extra);

  std::ofstream(dir / "config.yaml") << extra.at(kConfigExtra);
  ModelConfig back = models::LoadModelConfig(dir / "config.yaml");
  EXPECT_EQ(ToYaml(back), ToYaml(c));

  auto meta = nlohmann::json::parse(extra.at(kMetaExtra));
  EXPECT_EQ(meta.at("format"), "plex-torchscript-1");
  EXPECT_EQ(meta.at("context"), kContext);
  EXPECT_EQ(meta.at("cameras"), (std::vector<std::string>{"corner", "side"}));
  EXPECT_EQ(meta.at("uses_proprio"), true);
  EXPECT_EQ(meta.at("uses_timesteps"), true);
  EXPECT_NE(meta.at("signature").get<std::string>().find("forward(images: List[Tensor]"), std::string::npos);
  // no temporary left behind by the atomic write
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) files += e.path().filename() != "config.yaml";
  EXPECT_EQ(files, 1);
}

TEST(ExportTorchScript, ModuleChecksItsInputs) {
  torch::manual_seed(0);
  const ModelConfig c = TinyPlex(Case{"two", "relative", "relative", {"corner", "side"}});
  auto policy = RandomizedModel(c);
  plex::testing::TempDir dir;
  ExportTorchScript(*policy, dir / "policy.pt");
  auto module = torch::jit::load(dir / "policy.pt");
  Batch w = Window(c, 2, 3, false, 1);
  c10::List<torch::Tensor> one{w.obs.at("corner")}, goal{w.goal.at("corner"), w.goal.at("side")};
  try {
    module.forward({one, goal, torch::empty({0}), w.mask, torch::empty({0})});
    FAIL() << "a missing camera was accepted";
  } catch (const std::exception& e) {  // torch::jit::JITException
    EXPECT_NE(std::string(e.what()).find("images: expected 2 camera tensor(s)"), std::string::npos) << e.what();
  }
  // global positions: episode timesteps past the table are refused, as PositionTable does
  const ModelConfig g = TinyPlex(Case{"global", "global", "global"});
  auto global = RandomizedModel(g);
  ExportTorchScript(*global, dir / "global.pt");
  auto gm = torch::jit::load(dir / "global.pt");
  Batch late = Window(g, 1, 2, false, 2);
  late.timesteps.fill_(50);  // max_timestep = 50
  try {
    RunExport(gm, g, late);
    FAIL() << "timestep 50 was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("timesteps must be in [0, 50)"), std::string::npos) << e.what();
  }
}

TEST(ExportTorchScript, UnsupportedOptionsAreNamed) {
  torch::manual_seed(0);
  plex::testing::TempDir dir;
  auto expect_refused = [&](const ModelConfig& c, const std::string& fragment) {
    try {
      CheckExportable(c);
      FAIL() << "not refused: " << fragment;
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  ModelConfig gmm = TinyPlex(Case{"gmm"});
  gmm.action_head.kind = "gmm";
  auto policy = models::MakePolicy(gmm);
  EXPECT_THROW(ExportTorchScript(*policy, dir / "gmm.pt"), UserError);
  EXPECT_FALSE(fs::exists(dir / "gmm.pt"));
  expect_refused(gmm, "action_head.kind 'gmm'");

  ModelConfig bc = TinyPlex(Case{"bc"});
  bc.kind = "mlp_bc";
  expect_refused(bc, "model kind 'mlp_bc'");
  ModelConfig rnn = TinyPlex(Case{"bc_rnn"});
  rnn.kind = "bc_rnn";
  plex::testing::UseTinyRnn(&rnn);
  expect_refused(rnn, "model kind 'bc_rnn'");
  auto rnn_policy = models::MakePolicy(rnn);
  EXPECT_THROW(ExportTorchScript(*rnn_policy, dir / "bc_rnn.pt"), UserError);
  EXPECT_FALSE(fs::exists(dir / "bc_rnn.pt"));
  ModelConfig returns = TinyPlex(Case{"returns"});
  returns.condition_on_returns = true;
  expect_refused(returns, "condition_on_returns");
  ModelConfig actions = TinyPlex(Case{"actions"});
  actions.masked = {"proprio"};
  expect_refused(actions, "unmasked actions");
  ModelConfig fold = TinyPlex(Case{"fold"});
  fold.executor.context = 3;
  expect_refused(fold, "planner.context 4 with executor.context 3");
}

// Writes what the ctest chain export.cli_* needs (tests/export/CMakeLists.txt): a
// checkpoint, and inputs with the actions Act returns for them after LoadPolicy, as a
// torch.save()'d dict for tests/export/check_export.py. Directory: $PLEX_EXPORT_TEST_DIR,
// or a temporary one (then this test only checks the checkpoint round trip).
TEST(ExportFiles, WritesCheckpointAndExpectedActions) {
  torch::manual_seed(0);
  const ModelConfig c = TinyPlex(Case{"cli", "global", "absolute", {"corner", "side"}, false});
  auto policy = RandomizedModel(c);
  plex::testing::TempDir tmp;
  const char* env = std::getenv("PLEX_EXPORT_TEST_DIR");
  const std::string dir = env ? env : tmp.path();
  fs::create_directories(dir);
  checkpoint::SavePolicyCheckpoint(*policy, checkpoint::CheckpointMeta{}, (fs::path(dir) / "ckpt").string());
  auto loaded = checkpoint::LoadPolicy((fs::path(dir) / "ckpt").string());

  torch::NoGradGuard no_grad;
  Batch w = Window(c, 3, kContext - 1, false, 11);
  auto want = loaded->Act(w);
  ASSERT_TRUE(torch::equal(want, policy->Act(w)));
  models::TensorMap t{{"images/0", w.obs.at("corner")}, {"images/1", w.obs.at("side")},
                      {"goal/0", w.goal.at("corner")},  {"goal/1", w.goal.at("side")},
                      {"proprio", w.proprio},           {"mask", w.mask},
                      {"timesteps", w.timesteps},       {"expected", want}};
  models::SaveTensorDict(t, (fs::path(dir) / "inputs.pt").string());
  EXPECT_TRUE(fs::exists(fs::path(dir) / "inputs.pt"));
}

}  // namespace
}  // namespace plex::exporting
