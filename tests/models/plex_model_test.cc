// Golden parity of the whole PLEX model against the authors' implementation
// (tests/data/golden, README sections 3, 3b and 4), plus the behaviour the paper relies on.
#include "plex/models/plex_model.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "plex/models/freezing.h"
#include "plex/models/registry.h"
#include "tests/golden.h"

namespace plex::models {
namespace {

using plex::testing::AllClose;
using plex::testing::Golden;
using plex::testing::WithPrefix;
using torch::indexing::Slice;

ModelConfig GoldenConfig(const std::string& position) {
  ModelConfig c;
  c.kind = "plex";
  c.hidden = 64;
  c.obs.kind = "lowdim";
  c.obs.lowdim_dim = 10;
  c.proprio_dim = 4;
  c.action_dim = 4;
  c.masked = {};
  c.lookahead = 1;
  for (auto* t : {&c.planner, &c.executor}) {
    t->layers = 2;
    t->heads = 2;
    t->context = 5;
    t->position = position;
  }
  c.action_head.hidden_layers = 1;
  return c;
}

std::shared_ptr<PlexModelImpl> GoldenModel(const ModelConfig& c, const std::string& file) {
  auto m = std::dynamic_pointer_cast<PlexModelImpl>(MakePolicy(c));
  ImportReference(*m, m->ReferenceNames(), WithPrefix(Golden(file), "state_dict"), file + ".pt");
  m->eval();
  return m;
}

Batch GoldenBatch(const std::string& file) {
  const auto& g = Golden(file);
  Batch b;
  b.obs["state"] = g.at("input/obs");
  b.goal["state"] = g.at("input/goal");
  b.proprio = g.at("input/proprio");
  b.actions = g.at("input/actions");
  b.mask = g.at("input/mask");
  b.timesteps = g.at("input/timesteps");
  return b;
}

Batch GoldenEvalWindow(const std::string& file) {
  const auto& g = Golden(file);
  Batch w;
  w.obs["state"] = g.at("eval/obs").unsqueeze(0);  // [1,3,10]
  w.goal["state"] = g.at("eval/context");          // [1,10]
  w.proprio = g.at("eval/proprio").unsqueeze(0);
  w.actions = g.at("eval/actions").unsqueeze(0);
  w.mask = torch::ones({1, w.obs["state"].size(1)});
  w.timesteps = g.at("eval/timesteps").unsqueeze(0);
  return w;
}

// our parameter for each reference key
std::map<std::string, std::pair<torch::Tensor, bool>> ByReferenceKey(PlexModelImpl& m) {
  std::map<std::string, std::pair<torch::Tensor, bool>> out;
  auto params = m.named_parameters(true);
  for (const auto& n : m.ReferenceNames())
    if (!n.ours.empty() && params.find(n.ours)) out[n.reference] = {params[n.ours], n.transpose};
  return out;
}

void ExpectGradients(PlexModelImpl& m, const torch::Tensor& loss, const plex::testing::TensorMap& g,
                     const std::string& prefix, const std::string& label) {
  m.zero_grad();
  loss.backward({}, /*retain_graph=*/true);
  auto by_ref = ByReferenceKey(m);
  int checked = 0;
  for (const auto& [key, want] : WithPrefix(g, prefix)) {
    ASSERT_TRUE(by_ref.count(key)) << label << ": no parameter for " << key;
    auto [param, transpose] = by_ref.at(key);
    torch::Tensor got = param.grad().defined() ? param.grad() : torch::zeros_like(param);
    if (transpose) got = got.t();
    EXPECT_TRUE(AllClose(got, want, 1e-6, 1e-4)) << label << " " << key;
    ++checked;
  }
  EXPECT_GT(checked, 5) << label;
}

void ExpectForwardParity(PlexModelImpl& m, const Batch& b, const plex::testing::TensorMap& g,
                         bool predicted_path_matches) {
  auto out = m.Forward(b, LossWeights{});
  EXPECT_TRUE(AllClose(out.outputs.at("pred_obs_emb"), g.at("output/pred_obs_emb"), 1e-5));
  EXPECT_TRUE(AllClose(out.outputs.at("pred_obs_emb_sg"), g.at("output/pred_obs_emb"), 1e-5));
  EXPECT_TRUE(AllClose(out.outputs.at("target_obs_emb"), g.at("output/target_obs_emb"), 1e-5));
  EXPECT_TRUE(AllClose(out.outputs.at("actions_grounded_path"), g.at("output/actions_grounded_path"), 1e-5));
  EXPECT_TRUE(AllClose(out.losses.at("grounded"), g.at("loss/grounded"), 1e-5));
  EXPECT_TRUE(AllClose(out.losses.at("future"), g.at("loss/future"), 1e-5));
  if (predicted_path_matches) {
    EXPECT_TRUE(AllClose(out.outputs.at("actions_predicted_path"), g.at("output/actions_predicted_path"), 1e-5));
    EXPECT_TRUE(AllClose(out.losses.at("predicted"), g.at("loss/predicted"), 1e-5));
    EXPECT_TRUE(AllClose(out.losses.at("total"), g.at("loss/total"), 1e-5));
  }
}

TEST(PlexGolden, RelativeForwardLossesAndGradients) {
  const std::string f = "plex_relative_lowdim";
  const auto& g = Golden(f);
  auto m = GoldenModel(GoldenConfig("relative"), f);
  auto b = GoldenBatch(f);
  ExpectForwardParity(*m, b, g, true);
  auto out = m->Forward(b, LossWeights{});
  ExpectGradients(*m, out.losses.at("total"), g, "grad", "total");
  ExpectGradients(*m, out.losses.at("grounded"), g, "grad_grounded", "grounded");
  ExpectGradients(*m, out.losses.at("predicted"), g, "grad_predicted", "predicted");
  ExpectGradients(*m, out.losses.at("future"), g, "grad_future", "future");
}

TEST(PlexGolden, RelativeDeploymentPath) {
  const std::string f = "plex_relative_lowdim";
  auto m = GoldenModel(GoldenConfig("relative"), f);
  torch::NoGradGuard ng;
  EXPECT_TRUE(AllClose(m->Act(GoldenEvalWindow(f)).squeeze(0), Golden(f).at("eval/action"), 1e-5));
}

TEST(PlexGolden, MetaWorldMaskingProprioAndAction) {
  const std::string f = "plex_relative_lowdim";
  auto c = GoldenConfig("relative");
  c.masked = {"proprio", "action"};
  auto m = GoldenModel(c, f);
  const auto& g = Golden("plex_relative_lowdim_mwmask");
  ExpectForwardParity(*m, GoldenBatch(f), g, true);
  torch::NoGradGuard ng;
  EXPECT_TRUE(AllClose(m->Act(GoldenEvalWindow(f)).squeeze(0), g.at("eval/action"), 1e-5));
}

TEST(PlexGolden, AbsoluteWithReferenceQuirkMatchesEverything) {
  const std::string f = "plex_absolute_lowdim";
  const auto& g = Golden(f);
  auto c = GoldenConfig("absolute");
  c.pos_on_predicted = false;  // reproduce the reference's discarded position sum
  auto m = GoldenModel(c, f);
  auto b = GoldenBatch(f);
  ExpectForwardParity(*m, b, g, true);
  auto out = m->Forward(b, LossWeights{});
  ExpectGradients(*m, out.losses.at("total"), g, "grad", "total");
  ExpectGradients(*m, out.losses.at("future"), g, "grad_future", "future");
  torch::NoGradGuard ng;
  EXPECT_TRUE(AllClose(m->Act(GoldenEvalWindow(f)).squeeze(0), g.at("eval/action"), 1e-5));
}

TEST(PlexGolden, AbsoluteFixedAddsPositionsOnThePredictedPath) {
  const std::string f = "plex_absolute_lowdim";
  const auto& g = Golden(f);
  auto m = GoldenModel(GoldenConfig("absolute"), f);  // pos_on_predicted = true (our default)
  auto b = GoldenBatch(f);
  ExpectForwardParity(*m, b, g, /*predicted_path_matches=*/false);  // grounded + future unaffected
  auto out = m->Forward(b, LossWeights{});
  ExpectGradients(*m, out.losses.at("grounded"), g, "grad_grounded", "grounded");
  EXPECT_FALSE(AllClose(out.outputs.at("actions_predicted_path"), g.at("output/actions_predicted_path"), 1e-4));
}

TEST(PlexGolden, ExportWritesReferenceNamesBack) {
  const std::string f = "plex_relative_lowdim";
  auto m = GoldenModel(GoldenConfig("relative"), f);
  auto ref = WithPrefix(Golden(f), "state_dict");
  auto exported = ExportReference(*m, m->ReferenceNames());
  int compared = 0;
  for (const auto& [k, v] : exported) {
    ASSERT_TRUE(ref.count(k)) << k;
    EXPECT_TRUE(AllClose(v, ref.at(k), 0.0)) << k;
    ++compared;
  }
  // everything the reference holds is exported except the ignorable keys
  for (const auto& [k, v] : ref)
    if (!exported.count(k)) {
      EXPECT_TRUE(IsIgnorableReferenceKey(k) || k.rfind("return_encoder", 0) == 0) << k;
    }
  // 106 reference entries minus 23 ignorable ones (mask buffers, inv_freq, wte, unused
  // heads and placeholders, embed_inv_d_ln, the BC-mode return encoder)
  EXPECT_EQ(compared, 83);
}

TEST(PlexGolden, ExportedFileLoadsInPythonAsTheReferenceStateDict) {
  if (std::system("/usr/bin/python3 -c 'import torch' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-torch not installed (scripts/install-deps.sh installs it)";
  const std::string f = "plex_relative_lowdim";
  auto m = GoldenModel(GoldenConfig("relative"), f);
  const std::string path = ::testing::TempDir() + "plex_export_test.pt";
  SaveTensorDict(ExportReference(*m, m->ReferenceNames()), path);
  // Python reads it with torch.load and checks every tensor against the golden state_dict
  const std::string py =
      "import torch, sys\n"
      "ours = torch.load(sys.argv[1])\n"
      "ref = torch.load(sys.argv[2])\n"
      "bad = [k for k, v in ours.items() if not torch.equal(v, ref['state_dict/' + k])]\n"
      "sys.exit(0 if len(ours) == 83 and not bad else 1)\n";
  const std::string script = ::testing::TempDir() + "plex_export_test.py";
  std::ofstream(script) << py;
  const std::string cmd = "/usr/bin/python3 " + script + " " + path + " " + PLEX_GOLDEN_DIR + "/" + f + ".pt";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

TEST(PlexGolden, ImportRejectsWrongShapesAndUnknownKeys) {
  auto c = GoldenConfig("relative");
  auto m = std::dynamic_pointer_cast<PlexModelImpl>(MakePolicy(c));
  auto ref = WithPrefix(Golden("plex_relative_lowdim"), "state_dict");
  auto bad = ref;
  bad["image_obs_combiner.weight"] = torch::zeros({64, 11});
  try {
    ImportReference(*m, m->ReferenceNames(), bad, "bad.pt");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("image_obs_combiner.weight"), std::string::npos) << e.what();
  }
  auto extra = ref;
  extra["obs_transformer.h.2.ln_1.weight"] = torch::zeros({64});
  EXPECT_THROW(ImportReference(*m, m->ReferenceNames(), extra, "extra.pt"), UserError);
  // an absolute-encoding checkpoint into a relative model: missing r_net keys
  EXPECT_THROW(
      ImportReference(*m, m->ReferenceNames(), WithPrefix(Golden("plex_absolute_lowdim"), "state_dict"), "abs.pt"),
      UserError);
}

}  // namespace
}  // namespace plex::models
