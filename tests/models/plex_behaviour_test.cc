// Properties of the PLEX model the paper relies on, each of which breaks if the feature does.
#include <gtest/gtest.h>

#include "plex/models/freezing.h"
#include "plex/models/plex_model.h"
#include "plex/models/registry.h"
#include "plex/models/summary.h"
#include "plex/models/synthetic.h"
#include "tests/golden.h"
#include "tests/tiny_configs.h"

namespace plex::models {
namespace {

using plex::testing::AllClose;
using torch::indexing::Slice;

ModelConfig TinyLowdim(const std::string& position) {
  ModelConfig c;
  c.hidden = 16;
  c.obs.kind = "lowdim";
  c.obs.lowdim_dim = 6;
  c.proprio_dim = 3;
  c.action_dim = 2;
  c.masked = {};
  for (auto* t : {&c.planner, &c.executor}) {
    t->layers = 2;
    t->heads = 2;
    t->context = 6;
    t->position = position;
    t->max_timestep = 100;
  }
  return c;
}

ModelConfig TinyImage() {
  ModelConfig c = TinyLowdim("relative");
  plex::testing::UseTinyImages(&c.obs, {"corner", "side"});
  return c;
}

std::shared_ptr<PlexModelImpl> Make(const ModelConfig& c) {
  return std::dynamic_pointer_cast<PlexModelImpl>(MakePolicy(c));
}

// Adam steps on one fixed batch in train mode; returns the loss at each step (before it).
std::vector<double> TrainCurve(PolicyImpl& m, const Batch& b, const LossWeights& w, int steps, double lr) {
  torch::optim::Adam opt(m.parameters(), torch::optim::AdamOptions(lr));
  m.train();
  std::vector<double> curve;
  for (int s = 0; s < steps; ++s) {
    auto loss = m.Forward(b, w).losses.at("total");
    opt.zero_grad();
    loss.backward();
    opt.step();
    curve.push_back(loss.item<double>());
  }
  return curve;
}

double GradNorm(const torch::nn::Module& m, const std::string& prefix) {
  double sum = 0;
  for (const auto& p : m.named_parameters(true))
    if (p.key().rfind(prefix, 0) == 0 && p.value().grad().defined())
      sum += p.value().grad().pow(2).sum().item<double>();
  return std::sqrt(sum);
}

TEST(PlexBehaviour, PlannerLossNeverReachesEncodersExecutorLossesDo) {
  auto m = Make(TinyImage());
  auto b = SyntheticBatch(m->config(), 3, 7);
  m->train();
  for (const std::string loss : {"future", "grounded", "predicted"}) {
    LossWeights w{0, 0, 0, 0};
    (loss == "future" ? w.future : loss == "grounded" ? w.grounded : w.predicted) = 1.0;
    m->zero_grad();
    m->Forward(b, w).losses.at("total").backward();
    const bool encoders_expected = loss != "future";
    for (const auto& p : m->named_parameters(true)) {
      const auto& name = p.key();
      const bool encoder = name.rfind("obs_encoder.", 0) == 0 || name.rfind("image_combiner.", 0) == 0 ||
                           name.rfind("goal_combiner.", 0) == 0;
      if (!encoder) continue;
      const double g = p.value().grad().defined() ? p.value().grad().abs().sum().item<double>() : 0.0;
      if (!encoders_expected) {
        EXPECT_EQ(g, 0.0) << loss << " reached " << name;
      }
    }
    if (encoders_expected) {
      EXPECT_GT(GradNorm(*m, "obs_encoder.cameras.corner.trunk."), 0.0) << loss;
      EXPECT_GT(GradNorm(*m, "obs_encoder.cameras.side.fc."), 0.0) << loss;
      EXPECT_GT(GradNorm(*m, "image_combiner."), 0.0) << loss;
    } else {
      EXPECT_GT(GradNorm(*m, "planner."), 0.0);
      EXPECT_EQ(GradNorm(*m, "executor."), 0.0);
    }
  }
  // the predicted path trains the goal encoder through the planner; grounded does not
  m->zero_grad();
  m->Forward(b, LossWeights{0, 1, 0, 0}).losses.at("total").backward();
  EXPECT_GT(GradNorm(*m, "goal_combiner."), 0.0);
}

TEST(PlexBehaviour, RelativeIsInvariantToShiftingTimestepsGlobalIsNot) {
  for (const std::string pos : {"relative", "global"}) {
    auto m = Make(TinyLowdim(pos));
    m->eval();
    auto b = SyntheticBatch(m->config(), 3, 11);
    auto shifted = b;
    shifted.timesteps = b.timesteps + 17;
    torch::NoGradGuard ng;
    auto a = m->Forward(b, LossWeights{}).outputs, s = m->Forward(shifted, LossWeights{}).outputs;
    const bool same = AllClose(a.at("actions_predicted_path"), s.at("actions_predicted_path"), 1e-6) &&
                      AllClose(a.at("pred_obs_emb"), s.at("pred_obs_emb"), 1e-6);
    EXPECT_EQ(same, pos == "relative") << pos;
  }
}

TEST(PlexBehaviour, CausalityAndPaddingContentIndependence) {
  for (const std::string pos : {"relative", "absolute", "global"}) {
    auto m = Make(TinyLowdim(pos));
    m->eval();
    torch::NoGradGuard ng;
    auto b = SyntheticBatch(m->config(), 3, 5);  // row 2 has 2 padded steps
    auto base = m->Forward(b, LossWeights{}).outputs;
    // change step 4's observation, proprio and action: steps 0..3 keep their outputs
    auto c = b;
    c.obs["state"] = b.obs["state"].clone();
    c.obs["state"].index_put_({Slice(), 4}, torch::randn({3, 6}));
    c.proprio = b.proprio.clone();
    c.proprio.index_put_({Slice(), 4}, torch::randn({3, 3}));
    auto changed = m->Forward(c, LossWeights{}).outputs;
    // (padded query positions see only masked keys and so attend everywhere, as in the
    // reference: causality is a property of the real steps)
    auto real = b.mask.index({Slice(), Slice(0, 4)}).unsqueeze(-1);  // [B,4,1]
    for (const char* k : {"pred_obs_emb", "actions_predicted_path"}) {
      EXPECT_TRUE(AllClose(changed.at(k).index({Slice(), Slice(0, 4)}) * real,
                           base.at(k).index({Slice(), Slice(0, 4)}) * real, 1e-6))
          << pos << " " << k;
      EXPECT_FALSE(AllClose(changed.at(k).index({Slice(), 4}), base.at(k).index({Slice(), 4}), 1e-6))
          << pos << " " << k;
    }
    // garbage in the padded slots of row 2 changes none of its real outputs
    auto p = b;
    p.obs["state"] = b.obs["state"].clone();
    p.obs["state"].index_put_({2, Slice(0, 2)}, torch::randn({2, 6}) * 10);
    p.actions = b.actions.clone();
    p.actions.index_put_({2, Slice(0, 2)}, torch::randn({2, 2}));
    auto padded = m->Forward(p, LossWeights{}).outputs;
    for (const char* k : {"pred_obs_emb", "actions_predicted_path", "actions_grounded_path"})
      EXPECT_TRUE(AllClose(padded.at(k).index({2, Slice(2)}), base.at(k).index({2, Slice(2)}), 1e-5))
          << pos << " " << k;
  }
}

TEST(PlexBehaviour, LookaheadSetsWhichFrameThePlannerPredicts) {
  for (int L : {1, 3}) {
    auto c = TinyLowdim("relative");
    c.lookahead = L;
    auto m = Make(c);
    m->eval();
    torch::NoGradGuard ng;
    auto b = SyntheticBatch(c, 2, 4);  // K + L steps
    ASSERT_EQ(b.length(), c.planner.context + L);
    auto out = m->Forward(b, LossWeights{});
    auto want = m->image_combiner(b.obs["state"].index({Slice(), Slice(L, L + c.planner.context)}));
    EXPECT_TRUE(AllClose(out.outputs.at("target_obs_emb"), want, 1e-6)) << L;
    // a window that is not K' + L long for some 1 <= K' <= K is rejected
    auto bad = SyntheticBatch(c, 2, 4, c.planner.context + L + 1);
    EXPECT_THROW(m->Forward(bad, LossWeights{}), c10::Error);
  }
}

TEST(PlexBehaviour, FreezingChangesOnlyTunedParametersAfterAnOptimiserStep) {
  auto c = TinyImage();
  c.tune = {"none", "none", "last_block", "none", false};  // the paper's finetuning, styles only
  auto m = Make(c);
  std::map<std::string, torch::Tensor> before;
  for (const auto& p : m->named_parameters(true)) before[p.key()] = p.value().detach().clone();
  // the optimiser sees every parameter: requires_grad alone must keep frozen ones still
  torch::optim::AdamW opt(m->parameters(), torch::optim::AdamWOptions(1e-2).weight_decay(1e-2));
  m->train();
  auto out = m->Forward(SyntheticBatch(c, 2, 3), LossWeights{0, 1, 1, 0});
  opt.zero_grad();
  out.losses.at("total").backward();
  opt.step();
  int changed = 0;
  for (const auto& p : m->named_parameters(true)) {
    const bool tuned = p.key().rfind("planner.gpt.blocks.1.", 0) == 0 || p.key().rfind("planner.gpt.ln_f.", 0) == 0;
    const bool moved = !torch::equal(p.value(), before[p.key()]);
    EXPECT_EQ(p.value().requires_grad(), tuned) << p.key();
    if (!tuned) {
      EXPECT_FALSE(moved) << p.key();
    }
    changed += moved;
  }
  EXPECT_GT(changed, 5);
}

TEST(PlexBehaviour, TuneStylesSelectTheDocumentedParameters) {
  auto c = TinyImage();
  c.tune = {"fc", "none", "linear_probe", "last_block", false};
  auto m = Make(c);
  for (const auto& p : m->named_parameters(true)) {
    const auto& n = p.key();
    const bool want = n.find(".fc.") != std::string::npos || n.rfind("planner.gpt.ln_f.", 0) == 0 ||
                      n.rfind("executor.gpt.blocks.1.", 0) == 0 || n.rfind("executor.gpt.ln_f.", 0) == 0 ||
                      n.rfind("executor.action_head.", 0) == 0;
    EXPECT_EQ(p.value().requires_grad(), want) << n;
  }
}

// The authors' rule on top of the styles: the action head and the missing_* placeholders
// train in every stage; with it off, only what the styles name.
TEST(PlexBehaviour, ReferenceRuleTrainsTheActionHeadAndPlaceholdersInEveryStage) {
  auto c = TinyImage();
  auto extra = [](const std::string& n) {
    return n.rfind("executor.action_head.", 0) == 0 || n == "missing_proprio" || n == "missing_action" ||
           n == "missing_return";
  };
  for (bool rule : {true, false}) {
    c.tune = {"none", "none", "none", "none", rule};
    auto m = Make(c);
    int on = 0;
    for (const auto& p : m->named_parameters(true)) {
      EXPECT_EQ(p.value().requires_grad(), rule && extra(p.key())) << p.key() << " rule " << rule;
      on += p.value().requires_grad();
    }
    EXPECT_EQ(on, rule ? 3 + 2 * (c.action_head.hidden_layers + 1) : 0);
  }
  // finetuning (planner last block) with the rule: a predicted-loss step moves the head too
  c.tune = {"none", "none", "last_block", "none", true};
  auto m = Make(c);
  const auto head = m->executor->action_head->parameters()[0].detach().clone();
  torch::optim::AdamW opt(TrainableParameters(*m), torch::optim::AdamWOptions(1e-2));
  m->train();
  auto out = m->Forward(SyntheticBatch(c, 2, 3), LossWeights{0, 1, 1, 0});
  opt.zero_grad();
  out.losses.at("total").backward();
  opt.step();
  EXPECT_FALSE(torch::equal(head, m->executor->action_head->parameters()[0]));
}

TEST(PlexBehaviour, PaperFinetuningTrainsAboutFivePercent) {
  auto c = LoadModelConfig(std::string(PLEX_SOURCE_DIR) + "/experiments/configs/metaworld_paper_finetune.yaml");
  c.tune.reference_always_trainable = false;
  auto m = MakePolicy(c);
  auto r = ReportParameters(*m);
  EXPECT_EQ(r.trainable, 855808 + 512);  // last block + final LayerNorm of the planner
  const double frac = double(r.trainable) / r.total;
  EXPECT_GT(frac, 0.045);
  EXPECT_LT(frac, 0.055);
  // the reference's rule adds the action head (66,820) and the three placeholders
  c.tune.reference_always_trainable = true;
  EXPECT_EQ(ReportParameters(*MakePolicy(c)).trainable, 855808 + 512 + 66820 + 3 * 256);
}

TEST(PlexBehaviour, PaperMetaWorldCountsMatchTheReferenceBreakdown) {
  auto c = LoadModelConfig(std::string(PLEX_SOURCE_DIR) + "/experiments/configs/metaworld_paper.yaml");
  auto m = MakePolicy(c);
  auto s = Summarize(*m);
  std::map<std::string, SummaryLine> by;
  for (const auto& l : s.lines) by[l.component] = l;
  EXPECT_EQ(by["obs_encoder.cameras.corner.trunk"].params, 11176512);
  EXPECT_EQ(by["obs_encoder.cameras.corner.pool"].params, 16416);
  EXPECT_EQ(by["obs_encoder.cameras.corner.fc"].params, 4160);
  EXPECT_EQ(by["planner.gpt"].reference_params, 2568192);
  EXPECT_EQ(by["executor.gpt"].reference_params, 2568192);
  EXPECT_EQ(by["planner.gpt"].params, 3 * 855808 + 512);
  EXPECT_EQ(by["obs_token"].params, 131328);
  EXPECT_EQ(by["goal_combiner"].params, 82176);
  EXPECT_EQ(by["executor.action_head"].params, 66820);
  EXPECT_EQ(by["image_combiner"].params, 16640);
  EXPECT_EQ(by["proprio_encoder"].params, 2304);
  EXPECT_EQ(by["action_encoder"].params, 1280);
  EXPECT_EQ(by["planner.input_ln"].params, 512);
  EXPECT_EQ(s.reference_total, 16639405);
  EXPECT_EQ(s.total, 16639405 - 512 - 2056 - 257 - 512 - 768 - 512);
  EXPECT_EQ(s.trainable, s.total);
}

TEST(PlexBehaviour, TinyModelOverfitsASmallBatch) {
  auto c = TinyLowdim("relative");
  c.planner.resid_dropout = c.planner.attn_dropout = c.planner.embd_dropout = 0;
  c.executor.resid_dropout = c.executor.attn_dropout = c.executor.embd_dropout = 0;
  auto m = Make(c);
  auto curve = TrainCurve(*m, SyntheticBatch(c, 4, 9), LossWeights{1, 1, 0, 0}, 300, 3e-3);
  const double first = curve.front(), last = curve.back();
  EXPECT_LT(last, 0.1 * first) << first << " -> " << last;
}

TEST(Registry, EveryModelBuildsTrainsAndActs) {
  for (const auto& e : ModelRegistry()) {
    for (const std::string obs : {"lowdim", "image"}) {
      ModelConfig c = obs == "image" ? TinyImage() : TinyLowdim("relative");
      c.kind = e.kind;
      if (e.kind == "dt") c.planner.position = "global";
      c.mlp_hidden = {16};
      plex::testing::UseTinyRnn(&c);
      auto p = MakePolicy(c);
      auto b = SyntheticBatch(c, 2, 1);
      p->train();
      auto out = p->Forward(b, LossWeights{});
      ASSERT_TRUE(out.losses.count("total")) << e.kind;
      EXPECT_TRUE(std::isfinite(out.losses.at("total").item<double>())) << e.kind << " " << obs;
      // every term names its weight and reports the positions behind its mean (what
      // data-parallel training normalises by)
      double weighted = 0;
      for (const auto& [term, v] : out.losses) {
        if (term == "total") continue;
        weighted += LossWeights{}.Of(term) * v.item<double>();
        ASSERT_TRUE(out.loss_counts.count(term)) << e.kind << " " << term;
        const double n = out.loss_counts.at(term).item<double>();
        EXPECT_TRUE(n > 0 && n <= b.mask.numel() && n == std::floor(n)) << e.kind << " " << term << ": " << n;
      }
      EXPECT_NEAR(weighted, out.losses.at("total").item<double>(), 1e-5) << e.kind;
      out.losses.at("total").backward();
      p->eval();
      torch::NoGradGuard ng;
      auto w = b;
      for (auto& [k, v] : w.obs) v = v.index({Slice(), Slice(0, 3)});
      for (auto* t : {&w.proprio, &w.actions, &w.returns, &w.mask, &w.timesteps})
        if (t->defined()) *t = t->index({Slice(), Slice(0, 3)});
      auto a = p->Act(w);
      EXPECT_EQ(a.sizes(), torch::IntArrayRef({2, c.action_dim})) << e.kind << " " << obs;
    }
  }
}

TEST(PlexBehaviour, EveryActionHeadTrainsThroughTheExecutor) {
  for (const std::string head : {"deterministic", "gaussian", "gmm"}) {
    auto c = TinyLowdim("relative");
    c.action_head.kind = head;
    auto m = Make(c);
    auto b = SyntheticBatch(c, 2, 8);
    auto curve = TrainCurve(*m, b, LossWeights{1, 1, 0, 0}, 60, 3e-3);
    for (double l : curve) ASSERT_TRUE(std::isfinite(l)) << head;
    const double first = curve.front(), last = curve.back();
    auto a = m->Forward(b, LossWeights{1, 1, 0, 0}).outputs.at("actions_predicted_path");
    EXPECT_LE(a.abs().max().item<double>(), 1.0) << head;  // executed actions stay in [-1, 1]
    EXPECT_LT(last, first) << head;
  }
}

TEST(PlexBehaviour, SameSeedSameTrainingCurveOnCpu) {
  // random crops, dropout and initialisation all follow config.seed
  auto run = [](uint64_t seed) {
    auto c = TinyImage();
    c.seed = seed;
    auto m = Make(c);
    return TrainCurve(*m, SyntheticBatch(c, 2, 3), LossWeights{}, 3, 1e-3);
  };
  const auto a = run(5), b = run(5), c = run(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(PlexBehaviour, StagePresetsTrainWhatThePaperTrains) {
  auto m = Make(TinyLowdim("relative"));
  auto b = SyntheticBatch(m->config(), 2, 2);
  auto ex = m->Forward(b, StageLossWeights("ex")).losses;  // executor only: no planner pass
  EXPECT_TRUE(ex.count("grounded") && !ex.count("predicted") && !ex.count("future"));
  auto no_goal = b;  // visuomotor play data has no task: EX pretraining needs no goal
  no_goal.goal.clear();
  EXPECT_NO_THROW(m->Forward(no_goal, StageLossWeights("ex")));
  EXPECT_THROW(m->Forward(no_goal, StageLossWeights("pl")), c10::Error);
  auto pl = m->Forward(b, StageLossWeights("pl")).losses;
  EXPECT_TRUE(pl.count("future") && !pl.count("grounded") && !pl.count("predicted"));
  auto ft = m->Forward(b, StageLossWeights("ft")).losses;
  EXPECT_TRUE(ft.count("predicted") && ft.count("future") && !ft.count("grounded"));
  EXPECT_NEAR(ft.at("total").item<double>(), (ft.at("predicted") + ft.at("future")).item<double>(), 1e-6);
  EXPECT_THROW(StageLossWeights("pretrain"), UserError);
}

// PL pretraining from the embedding cache: with the encoder frozen, features computed once in
// eval mode give exactly the losses and planner gradients of the image batch; with a trainable
// encoder they are refused
TEST(PlexBehaviour, CachedEncoderFeaturesReplaceImagesWhenTheEncoderIsFrozen) {
  ModelConfig c = TinyImage();
  c.tune.image_encoder = "none";
  auto m = Make(c);
  m->eval();
  auto images = SyntheticBatch(c, 2, 3);
  const int64_t B = images.batch_size(), T = images.length();
  Batch cached = images;
  {
    torch::NoGradGuard no_grad;
    cached.obs = {{kFeaturesKey, m->EncodeObservations(images.obs, B, T)}};
    TensorMap goal;
    for (const auto& [k, v] : images.goal) goal[k] = v.unsqueeze(1);
    cached.goal = {{kFeaturesKey, m->EncodeObservations(goal, B, 1).squeeze(1)}};
  }
  auto a = m->Forward(images, StageLossWeights("pl")).losses.at("total");
  auto b = m->Forward(cached, StageLossWeights("pl")).losses.at("total");
  EXPECT_TRUE(AllClose(a, b, 1e-6, 0));
  a.backward();
  auto grad_images = m->planner->parameters()[0].grad().clone();
  m->zero_grad();
  b.backward();
  EXPECT_TRUE(AllClose(grad_images, m->planner->parameters()[0].grad(), 1e-6, 1e-5));

  auto trainable = Make(TinyImage());  // tune.image_encoder: all
  EXPECT_THROW(trainable->Forward(cached, StageLossWeights("pl")), c10::Error);
  Batch wrong = cached;
  wrong.obs[kFeaturesKey] = wrong.obs[kFeaturesKey].index({Slice(), Slice(), Slice(0, 5)});
  EXPECT_THROW(m->Forward(wrong, StageLossWeights("pl")), c10::Error);
}

TEST(Registry, UnknownKindIsAUserError) {
  ModelConfig c = TinyLowdim("relative");
  c.kind = "transformer-xl";
  EXPECT_THROW(MakePolicy(c), UserError);
}

}  // namespace
}  // namespace plex::models
