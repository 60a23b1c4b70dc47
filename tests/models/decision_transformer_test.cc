#include "plex/models/decision_transformer.h"

#include <gtest/gtest.h>

#include "plex/core/error.h"
#include "plex/models/reference_interop.h"
#include "tests/golden.h"
#include "tests/tiny_configs.h"

namespace plex::models {
namespace {

using plex::testing::AllClose;
using plex::testing::Golden;
using plex::testing::WithPrefix;
using torch::indexing::Slice;

// The dt_global_lowdim configuration (golden README section 5): full-state mode, so no
// proprio (the reference passes None), real action tokens, return-to-go conditioning.
ModelConfig GoldenConfig() {
  ModelConfig c;
  c.kind = "dt";
  c.hidden = 64;
  c.planner.layers = 2;
  c.planner.heads = 2;
  c.planner.context = 5;
  c.planner.position = "global";
  c.planner.max_timestep = 2000;
  c.obs.kind = "lowdim";
  c.obs.lowdim_dim = 10;
  c.proprio_dim = 0;
  c.action_dim = 4;
  c.masked = {};
  c.condition_on_returns = true;
  c.action_head.kind = "deterministic";
  c.action_head.hidden_layers = 0;
  return c;
}

Batch GoldenBatch(const plex::testing::TensorMap& g) {
  Batch b;
  b.obs["state"] = g.at("input/states");
  b.actions = g.at("input/actions");
  b.returns = g.at("input/returns_to_go");
  b.mask = g.at("input/mask");
  b.timesteps = g.at("input/timesteps");
  return b;
}

DecisionTransformer GoldenDT() {
  const auto& g = Golden("dt_global_lowdim");
  DecisionTransformer dt(GoldenConfig());
  ImportReference(*dt, dt->ReferenceNames(), WithPrefix(g, "state_dict"), "dt_global_lowdim.pt");
  dt->eval();
  return dt;
}

TEST(DecisionTransformer, GoldenForwardLossAndGradients) {
  const auto& g = Golden("dt_global_lowdim");
  auto dt = GoldenDT();
  auto out = dt->Forward(GoldenBatch(g), LossWeights{});
  // padded positions too: gpt2.cc replicates the reference's masking constants
  EXPECT_TRUE(AllClose(out.outputs.at("actions"), g.at("output/actions"), 1e-5));
  EXPECT_TRUE(AllClose(out.losses.at("action"), g.at("loss/action"), 1e-5));
  EXPECT_TRUE(AllClose(out.losses.at("total"), g.at("loss/action"), 1e-5));

  out.losses.at("total").backward();
  auto params = dt->named_parameters();
  int checked = 0;
  for (const auto& n : dt->ReferenceNames()) {
    auto it = g.find("grad/" + n.reference);
    if (n.ours.empty() || it == g.end()) continue;
    const auto& p = params[n.ours];
    ASSERT_TRUE(p.grad().defined()) << n.ours;
    auto grad = n.transpose ? p.grad().t() : p.grad();
    EXPECT_TRUE(AllClose(grad, it->second, 1e-6, 1e-4)) << n.ours << " [" << n.reference << "]";
    ++checked;
  }
  EXPECT_EQ(checked, 13);                                          // every grad/ entry except the timestep table slice
  auto table_grad = params["timestep_table.table.weight"].grad();  // [2000,64]
  EXPECT_TRUE(AllClose(table_grad.index({Slice(0, 64)}), g.at("grad/embed_timestep.weight[0:64]"), 1e-6, 1e-4));
  EXPECT_EQ(table_grad.index({Slice(64)}).abs().max().item<float>(), 0.0f);
}

TEST(DecisionTransformer, GoldenDeploymentPath) {
  const auto& g = Golden("dt_global_lowdim");
  auto dt = GoldenDT();
  // one episode with three steps so far; Act pads it to K = 5 (mask [0,0,1,1,1])
  Batch w;
  w.obs["state"] = g.at("eval/states").unsqueeze(0);       // [1,3,10]
  w.actions = g.at("eval/actions").unsqueeze(0);           // [1,3,4]
  w.returns = g.at("eval/returns_to_go").view({1, 3, 1});  // [1,3,1]
  w.timesteps = g.at("eval/timesteps").unsqueeze(0);       // [1,3]
  w.mask = torch::ones({1, 3});
  torch::NoGradGuard ng;
  auto a = dt->Act(w);
  ASSERT_EQ(a.sizes(), torch::IntArrayRef({1, 4}));
  EXPECT_TRUE(AllClose(a[0], g.at("eval/action"), 1e-5));
  // no mask at all means an unpadded window
  w.mask = torch::Tensor();
  EXPECT_TRUE(AllClose(dt->Act(w)[0], g.at("eval/action"), 1e-5));
}

TEST(DecisionTransformer, ImportRejectsWrongShapeNamingTheKey) {
  const auto& g = Golden("dt_global_lowdim");
  DecisionTransformer dt(GoldenConfig());
  auto ref = WithPrefix(g, "state_dict");
  ref["return_encoder.weight"] = torch::zeros({64, 2});
  try {
    ImportReference(*dt, dt->ReferenceNames(), ref, "broken.pt");
    FAIL() << "no error";
  } catch (const plex::UserError& e) {
    EXPECT_NE(std::string(e.what()).find("return_encoder.weight"), std::string::npos) << e.what();
  }
  // a configuration mismatch (relative attention vs the file's global table) is reported
  auto c = GoldenConfig();
  c.planner.position = "relative";
  DecisionTransformer rel(c);
  try {
    ImportReference(*rel, rel->ReferenceNames(), WithPrefix(g, "state_dict"), "dt_global_lowdim.pt");
    FAIL() << "no error";
  } catch (const plex::UserError& e) {
    EXPECT_NE(std::string(e.what()).find("transformer.h.0.attn.r_net.weight"), std::string::npos) << e.what();
  }
  // and so is a table the model lacks, once the relative-only keys are out of the way
  auto ref2 = WithPrefix(g, "state_dict");
  for (const auto& n : rel->ReferenceNames())
    if (!ref2.count(n.reference) && !n.ours.empty()) ref2[n.reference] = rel->named_parameters()[n.ours].detach();
  try {
    ImportReference(*rel, rel->ReferenceNames(), ref2, "dt_global_lowdim.pt");
    FAIL() << "no error";
  } catch (const plex::UserError& e) {
    EXPECT_NE(std::string(e.what()).find("embed_timestep.weight"), std::string::npos) << e.what();
  }
}

// A small DT and a random full batch (no padding) for behaviour tests.
ModelConfig SmallConfig(const std::string& position) {
  ModelConfig c = GoldenConfig();
  c.hidden = 16;
  c.planner.context = 4;
  c.planner.position = position;
  c.planner.max_timestep = 64;
  c.planner.resid_dropout = c.planner.attn_dropout = c.planner.embd_dropout = 0.0;
  c.obs.lowdim_dim = 3;
  c.action_dim = 2;
  return c;
}

Batch RandomBatch(int64_t B, int64_t T, int64_t F, int64_t A, int64_t first_timestep) {
  Batch b;
  b.obs["state"] = torch::randn({B, T, F});
  b.actions = torch::rand({B, T, A}) * 1.6 - 0.8;
  b.returns = torch::randn({B, T, 1});
  b.mask = torch::ones({B, T});
  b.timesteps = (torch::arange(T, torch::kLong) + first_timestep).unsqueeze(0).expand({B, T}).contiguous();
  return b;
}

TEST(DecisionTransformer, GlobalEncodingSeesTimestepsRelativeDoesNot) {
  for (const std::string pos : {"global", "relative", "absolute"}) {
    torch::manual_seed(10);
    DecisionTransformer dt(SmallConfig(pos));
    dt->eval();
    torch::NoGradGuard ng;
    Batch b = RandomBatch(2, 4, 3, 2, 5);
    Batch shifted = b;
    shifted.timesteps = b.timesteps + 20;
    auto y = dt->Forward(b, LossWeights{}).outputs.at("actions");
    auto y_shifted = dt->Forward(shifted, LossWeights{}).outputs.at("actions");
    if (pos == "global")
      EXPECT_FALSE(AllClose(y, y_shifted, 1e-4)) << "global encoding ignored the timesteps";
    else
      EXPECT_TRUE(AllClose(y, y_shifted, 1e-5)) << pos;
  }
}

TEST(DecisionTransformer, Causality) {
  for (const std::string pos : {"global", "relative"}) {
    torch::manual_seed(11);
    DecisionTransformer dt(SmallConfig(pos));
    dt->eval();
    torch::NoGradGuard ng;
    Batch b = RandomBatch(2, 4, 3, 2, 0);
    auto y = dt->Forward(b, LossWeights{}).outputs.at("actions");  // [2,4,2]
    const int64_t t = 2;
    // every input of step t: the actions at steps < t must not move
    Batch c = b;
    c.obs["state"] = b.obs["state"].clone();
    c.obs["state"].index_put_({Slice(), t}, torch::randn({2, 3}));
    c.actions = b.actions.clone();
    c.actions.index_put_({Slice(), t}, torch::rand({2, 2}));
    c.returns = b.returns.clone();
    c.returns.index_put_({Slice(), t}, torch::randn({2, 1}));
    auto y2 = dt->Forward(c, LossWeights{}).outputs.at("actions");
    EXPECT_TRUE(AllClose(y.index({Slice(), Slice(0, t)}), y2.index({Slice(), Slice(0, t)}), 0.0)) << pos;
    EXPECT_FALSE(AllClose(y.index({Slice(), t}), y2.index({Slice(), t}), 1e-6)) << pos;
    // the action token comes after the state token it is predicted from: a_t cannot leak
    Batch d = b;
    d.actions = b.actions.clone();
    d.actions.index_put_({Slice(), t}, torch::rand({2, 2}));
    auto y3 = dt->Forward(d, LossWeights{}).outputs.at("actions");
    EXPECT_TRUE(AllClose(y.index({Slice(), Slice(0, t + 1)}), y3.index({Slice(), Slice(0, t + 1)}), 0.0)) << pos;
  }
}

TEST(DecisionTransformer, OverfitsAFixedBatch) {
  torch::manual_seed(12);
  auto c = SmallConfig("global");
  c.hidden = 32;
  DecisionTransformer dt(c);
  dt->train();
  Batch b = RandomBatch(4, 4, 3, 2, 3);
  b.mask.index_put_({0, Slice(0, 2)}, 0.0);  // some left padding
  torch::optim::Adam opt(dt->parameters(), torch::optim::AdamOptions(3e-3));
  const double first = dt->Forward(b, LossWeights{}).losses.at("total").item<double>();
  double last = first;
  for (int step = 0; step < 300 && last > 0.1 * first; ++step) {
    opt.zero_grad();
    auto loss = dt->Forward(b, LossWeights{}).losses.at("total");
    loss.backward();
    opt.step();
    last = loss.item<double>();
  }
  EXPECT_LT(last, 0.1 * first) << "first " << first << " last " << last;
}

TEST(DecisionTransformer, BcModeAndMaskedActionsUsePlaceholders) {
  torch::manual_seed(13);
  auto c = SmallConfig("absolute");
  c.condition_on_returns = false;
  c.masked = {"action"};
  DecisionTransformer dt(c);
  auto names = dt->named_parameters();
  EXPECT_TRUE(names.contains("missing_action") && names.contains("missing_return"));
  EXPECT_FALSE(names.contains("action_encoder.weight") || names.contains("return_encoder.weight"));
  dt->eval();
  Batch b = RandomBatch(2, 3, 3, 2, 0);
  b.returns = torch::Tensor();  // not needed in BC mode
  auto out = dt->Forward(b, LossWeights{});
  EXPECT_EQ(out.outputs.at("actions").sizes(), torch::IntArrayRef({2, 3, 2}));
  // actions only serve as targets: changing them changes no prediction
  Batch b2 = b;
  b2.actions = torch::rand({2, 3, 2});
  EXPECT_TRUE(AllClose(dt->Forward(b2, LossWeights{}).outputs.at("actions"), out.outputs.at("actions"), 0.0));
  out.losses.at("total").backward();
  EXPECT_TRUE(dt->missing_action.grad().defined());
}

TEST(DecisionTransformer, ExportImportRoundTrip) {
  for (const std::string pos : {"global", "relative"}) {
    torch::manual_seed(14);
    auto c = SmallConfig(pos);
    c.masked = {"action"};
    DecisionTransformer a(c), b(c);
    auto ref = ExportReference(*a, a->ReferenceNames());
    EXPECT_TRUE(ref.count("missing_action_embedding")) << pos;
    ImportReference(*b, b->ReferenceNames(), ref, "roundtrip");
    a->eval();
    b->eval();
    Batch batch = RandomBatch(2, 4, 3, 2, 1);
    torch::NoGradGuard ng;
    EXPECT_TRUE(AllClose(a->Forward(batch, LossWeights{}).outputs.at("actions"),
                         b->Forward(batch, LossWeights{}).outputs.at("actions"), 0.0))
        << pos;
  }
}

TEST(DecisionTransformer, ActCropsLongWindowsToTheContext) {
  torch::manual_seed(15);
  DecisionTransformer dt(SmallConfig("global"));
  dt->eval();
  torch::NoGradGuard ng;
  Batch longer = RandomBatch(2, 7, 3, 2, 10);
  Batch last4;
  for (const auto& [k, v] : longer.obs) last4.obs[k] = v.index({Slice(), Slice(3, 7)});
  last4.actions = longer.actions.index({Slice(), Slice(3, 7)});
  last4.returns = longer.returns.index({Slice(), Slice(3, 7)});
  last4.mask = longer.mask.index({Slice(), Slice(3, 7)});
  last4.timesteps = longer.timesteps.index({Slice(), Slice(3, 7)});
  auto a = dt->Act(longer);
  EXPECT_EQ(a.sizes(), torch::IntArrayRef({2, 2}));
  EXPECT_TRUE(AllClose(a, dt->Forward(last4, LossWeights{}).outputs.at("actions").select(1, 3), 1e-6));
  // training windows longer than the context are an error naming the sizes
  EXPECT_THROW(dt->Forward(longer, LossWeights{}), c10::Error);
}

TEST(DecisionTransformer, ApplyTuneStyles) {
  torch::manual_seed(16);
  DecisionTransformer dt(SmallConfig("global"));
  auto trainable = [&](const std::string& name) { return dt->named_parameters()[name].requires_grad(); };
  TuneConfig t;
  t.executor = "last_block";
  t.embeddings = "none";
  dt->ApplyTune(t);
  EXPECT_FALSE(trainable("transformer.blocks.0.attn.qkv.weight"));
  EXPECT_TRUE(trainable("transformer.blocks.1.attn.qkv.weight"));
  EXPECT_TRUE(trainable("transformer.ln_f.weight"));
  EXPECT_TRUE(trainable("action_head.out.weight"));
  EXPECT_FALSE(trainable("state_encoder.weight"));
  EXPECT_FALSE(trainable("embed_ln.weight"));
  EXPECT_FALSE(trainable("timestep_table.table.weight"));
  t.executor = "linear_probe";
  t.embeddings = "all";
  dt->ApplyTune(t);
  EXPECT_FALSE(trainable("transformer.blocks.1.attn.qkv.weight"));
  EXPECT_TRUE(trainable("transformer.ln_f.weight"));
  EXPECT_TRUE(trainable("action_head.out.weight"));
  EXPECT_TRUE(trainable("state_encoder.weight"));
  EXPECT_TRUE(trainable("timestep_table.table.weight"));
  t.executor = "none";
  t.embeddings = "none";
  dt->ApplyTune(t);
  // the reference's rule: the head (and any placeholder) trains whatever the styles say
  EXPECT_TRUE(trainable("action_head.out.weight"));
  EXPECT_FALSE(trainable("state_encoder.weight"));
  t.reference_always_trainable = false;
  dt->ApplyTune(t);
  EXPECT_FALSE(trainable("action_head.out.weight"));
  t.embeddings = "some";
  EXPECT_THROW(dt->ApplyTune(t), plex::UserError);
}

TEST(DecisionTransformer, MissingInputsNameTheTensor) {
  torch::manual_seed(17);
  DecisionTransformer dt(SmallConfig("global"));
  Batch b = RandomBatch(2, 3, 3, 2, 0);
  b.timesteps = torch::Tensor();
  try {
    dt->Forward(b, LossWeights{});
    FAIL() << "no error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("timesteps"), std::string::npos) << e.what();
  }
  b = RandomBatch(2, 3, 3, 2, 0);
  b.obs["state"] = torch::randn({2, 3, 5});
  EXPECT_THROW(dt->Forward(b, LossWeights{}), c10::Error);
}

TEST(DecisionTransformer, ImageObservationsWithProprio) {
  torch::manual_seed(18);
  auto c = SmallConfig("global");
  plex::testing::UseTinyImages(&c.obs, {"corner", "wrist"});
  c.proprio_dim = 3;
  DecisionTransformer dt(c);
  // two cameras of 8 features each, then the raw proprio
  EXPECT_EQ(dt->state_encoder->weight.size(1), 2 * 8 + 3);
  Batch b = RandomBatch(2, 3, 3, 2, 0);
  b.obs.clear();
  for (const char* cam : {"corner", "wrist"}) b.obs[cam] = torch::randint(0, 256, {2, 3, 3, 16, 16}, torch::kUInt8);
  b.proprio = torch::randn({2, 3, 3});
  auto out = dt->Forward(b, LossWeights{});
  EXPECT_EQ(out.outputs.at("actions").sizes(), torch::IntArrayRef({2, 3, 2}));
  out.losses.at("total").backward();
  EXPECT_TRUE(dt->obs_encoder->camera("wrist")->fc->weight.grad().defined());
  dt->eval();
  EXPECT_EQ(dt->Act(b).sizes(), torch::IntArrayRef({2, 2}));
  // fc tuning trains only each camera's final Linear inside the encoder
  TuneConfig t;
  t.image_encoder = "fc";
  dt->ApplyTune(t);
  for (const auto& p : dt->obs_encoder->named_parameters())
    EXPECT_EQ(p.value().requires_grad(), p.key().find(".fc.") != std::string::npos) << p.key();
  // the observation path has no reference counterpart
  for (const auto& n : dt->ReferenceNames()) EXPECT_NE(n.ours.rfind("state_encoder", 0), 0u) << n.ours;
}

}  // namespace
}  // namespace plex::models
