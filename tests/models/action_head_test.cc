#include "plex/models/action_head.h"

#include <gtest/gtest.h>

#include <cmath>

#include "plex/core/error.h"
#include "tests/golden.h"

namespace plex::models {
namespace {

using plex::testing::AllClose;
using torch::indexing::Slice;

ActionHeadConfig Head(const std::string& kind, int hidden_layers = 1, int modes = 3) {
  ActionHeadConfig c;
  c.kind = kind;
  c.hidden_layers = hidden_layers;
  c.modes = modes;
  c.min_std = 1e-4;
  return c;
}

TEST(ActionHead, RawDimsAndParameterNames) {
  torch::manual_seed(0);
  ActionHead det(Head("deterministic", 2), 8, 3);
  EXPECT_EQ(det->raw_dim(), 3);
  auto names = det->named_parameters().keys();
  EXPECT_EQ(names, (std::vector<std::string>{"mlp.0.weight", "mlp.0.bias", "mlp.2.weight", "mlp.2.bias", "out.weight",
                                             "out.bias"}));
  EXPECT_EQ(ActionHead(Head("gaussian"), 8, 3)->raw_dim(), 6);
  EXPECT_EQ(ActionHead(Head("gmm", 1, 5), 8, 3)->raw_dim(), 5 * 7);
  ActionHead bare(Head("deterministic", 0), 8, 3);  // DT head: the output Linear only
  EXPECT_EQ(bare->named_parameters().size(), 2u);
  EXPECT_EQ(bare->forward(torch::randn({2, 4, 8})).sizes(), torch::IntArrayRef({2, 4, 3}));
  EXPECT_THROW(ActionHead(Head("beta"), 8, 3), plex::UserError);
}

TEST(ActionHead, DeterministicLossIsMeanSquaredErrorOverActionDims) {
  torch::manual_seed(1);
  ActionHead head(Head("deterministic"), 8, 4);
  auto raw = head->forward(torch::randn({2, 5, 8}));  // [2,5,4]
  auto target = torch::rand({2, 5, 4}) * 2 - 1;
  auto loss = head->Loss(raw, target);
  ASSERT_EQ(loss.sizes(), torch::IntArrayRef({2, 5}));
  EXPECT_TRUE(AllClose(loss, (raw.tanh() - target).pow(2).mean(-1), 1e-7));
  EXPECT_TRUE(AllClose(head->Mode(raw), raw.tanh(), 0.0));
  torch::Generator gen = at::detail::createCPUGenerator(3);
  EXPECT_TRUE(AllClose(head->Sample(raw, gen), raw.tanh(), 0.0));
}

TEST(ActionHead, GaussianLossIsPerPositionNll) {
  torch::manual_seed(2);
  const int64_t a = 3;
  ActionHead head(Head("gaussian"), 8, a);
  auto raw = head->forward(torch::randn({2, 4, 8})) * 3;  // [2,4,6]
  auto target = torch::rand({2, 4, a}) * 2 - 1;
  auto loss = head->Loss(raw, target);
  // the reference broadcast [B,K,a] against [B,K,1]; ours is one value per position
  ASSERT_EQ(loss.sizes(), torch::IntArrayRef({2, 4}));
  auto mean = raw.index({"...", Slice(0, a)}).tanh();
  auto std = torch::nn::functional::softplus(raw.index({"...", Slice(a, 2 * a)})) + 1e-4;
  auto var = std * std;
  auto nll = 0.5 * (target - mean).pow(2) / var + 0.5 * (2 * M_PI * var).log();  // [2,4,a]
  EXPECT_TRUE(AllClose(loss, nll.mean(-1), 1e-5, 1e-5));
  EXPECT_EQ(head->Mode(raw).sizes(), torch::IntArrayRef({2, 4, a}));
  EXPECT_TRUE(AllClose(head->Mode(raw), mean, 0.0));
  torch::Generator gen = at::detail::createCPUGenerator(4);
  auto s = head->Sample(raw, gen);
  EXPECT_EQ(s.sizes(), torch::IntArrayRef({2, 4, a}));
  EXPECT_LE(s.abs().max().item<double>(), 1.0);
}

// Hand-written mixture likelihood, one position and one component at a time.
double MixtureNll(const torch::Tensor& raw, const torch::Tensor& y, int64_t M, int64_t a, double min_std) {
  auto r = raw.to(torch::kDouble), t = y.to(torch::kDouble);
  std::vector<double> logits(M), terms(M);
  double max_logit = -1e300;
  for (int64_t k = 0; k < M; ++k) {
    logits[k] = r[2 * M * a + k].item<double>();
    max_logit = std::max(max_logit, logits[k]);
  }
  double norm = 0;
  for (int64_t k = 0; k < M; ++k) norm += std::exp(logits[k] - max_logit);
  const double log_norm = max_logit + std::log(norm);
  for (int64_t k = 0; k < M; ++k) {
    double lp = logits[k] - log_norm;
    for (int64_t d = 0; d < a; ++d) {
      const double mu = std::tanh(r[k * a + d].item<double>());
      const double x = r[M * a + k * a + d].item<double>();
      const double s = (x > 30 ? x : std::log1p(std::exp(x))) + min_std;
      const double z = (t[d].item<double>() - mu) / s;
      lp += -0.5 * z * z - std::log(s) - 0.5 * std::log(2 * M_PI);
    }
    terms[k] = lp;
  }
  double mx = *std::max_element(terms.begin(), terms.end()), sum = 0;
  for (double v : terms) sum += std::exp(v - mx);
  return -(mx + std::log(sum)) / static_cast<double>(a);
}

TEST(ActionHead, GmmLossMatchesHandWrittenMixture) {
  torch::manual_seed(3);
  const int64_t M = 4, a = 2;
  ActionHead head(Head("gmm", 1, M), 8, a);
  auto raw = torch::randn({3, 2, M * (2 * a + 1)}) * 2;
  auto target = torch::rand({3, 2, a}) * 2 - 1;
  auto loss = head->Loss(raw, target);
  ASSERT_EQ(loss.sizes(), torch::IntArrayRef({3, 2}));
  for (int64_t i = 0; i < 3; ++i)
    for (int64_t t = 0; t < 2; ++t)
      EXPECT_NEAR(loss[i][t].item<double>(), MixtureNll(raw[i][t], target[i][t], M, a, 1e-4), 1e-4)
          << "position " << i << "," << t;
}

TEST(ActionHead, GmmLossFiniteForExtremeInputs) {
  const int64_t M = 3, a = 2;
  ActionHead head(Head("gmm", 0, M), 4, a);
  for (double v : {-1e4, -50.0, 50.0, 1e4}) {
    auto raw = torch::full({2, M * (2 * a + 1)}, v).requires_grad_();
    auto target = torch::tensor({{1.0f, -1.0f}, {0.0f, 0.5f}});
    auto loss = head->Loss(raw, target);
    EXPECT_TRUE(torch::isfinite(loss).all().item<bool>()) << "raw = " << v;
    loss.sum().backward();
    EXPECT_TRUE(torch::isfinite(raw.grad()).all().item<bool>()) << "raw = " << v;
  }
}

TEST(ActionHead, GmmFitsBimodalTargets) {
  torch::manual_seed(4);
  const int64_t a = 2;
  ActionHead head(Head("gmm", 1, 2), 4, a);
  // the same input maps to two different targets: only a mixture can fit both
  auto x = torch::ones({64, 4});
  auto target = torch::cat({torch::full({32, a}, 0.6), torch::full({32, a}, -0.6)}) + 0.02 * torch::randn({64, a});
  torch::optim::Adam opt(head->parameters(), torch::optim::AdamOptions(1e-2));
  const double before = head->Loss(head->forward(x), target).mean().item<double>();
  double after = before;
  for (int step = 0; step < 300; ++step) {
    opt.zero_grad();
    auto loss = head->Loss(head->forward(x), target).mean();
    loss.backward();
    opt.step();
    after = loss.item<double>();
  }
  EXPECT_LT(after, before - 1.0) << "before " << before << " after " << after;
  // both modes are represented: samples fall on both sides
  torch::Generator gen = at::detail::createCPUGenerator(5);
  auto s = head->Sample(head->forward(x), gen);  // [64,a]
  EXPECT_GT((s.select(1, 0) > 0.3).sum().item<int64_t>(), 8);
  EXPECT_GT((s.select(1, 0) < -0.3).sum().item<int64_t>(), 8);
  auto mode = head->Mode(head->forward(x.slice(0, 0, 1)));  // [1,a]
  EXPECT_NEAR(std::abs(mode[0][0].item<double>()), 0.6, 0.1);
}

TEST(ActionHead, GmmModeIsMeanOfMostLikelyComponent) {
  const int64_t M = 3, a = 2;
  ActionHead head(Head("gmm", 0, M), 4, a);
  auto raw = torch::zeros({2, 5, M * (2 * a + 1)});
  // component k's raw means are 0.1*(k+1); the logits favour component 2 in row 0 and
  // component 0 in row 1
  for (int64_t k = 0; k < M; ++k) raw.index_put_({"...", Slice(k * a, (k + 1) * a)}, 0.1 * (k + 1));
  raw.index_put_({0, "...", 2 * M * a + 2}, 5.0);
  raw.index_put_({1, "...", 2 * M * a + 0}, 5.0);
  auto mode = head->Mode(raw);
  ASSERT_EQ(mode.sizes(), torch::IntArrayRef({2, 5, a}));
  EXPECT_TRUE(AllClose(mode[0], torch::full({5, a}, std::tanh(0.3)), 1e-6));
  EXPECT_TRUE(AllClose(mode[1], torch::full({5, a}, std::tanh(0.1)), 1e-6));
  torch::Generator gen = at::detail::createCPUGenerator(6);
  auto s = head->Sample(raw, gen);
  EXPECT_EQ(s.sizes(), torch::IntArrayRef({2, 5, a}));
  EXPECT_LE(s.abs().max().item<double>(), 1.0);
}

TEST(ActionHead, SampleIsReproducibleWithTheSameGenerator) {
  torch::manual_seed(7);
  ActionHead head(Head("gmm", 1, 3), 8, 2);
  auto raw = head->forward(torch::randn({4, 8}));
  torch::Generator g1 = at::detail::createCPUGenerator(11), g2 = at::detail::createCPUGenerator(11);
  EXPECT_TRUE(AllClose(head->Sample(raw, g1), head->Sample(raw, g2), 0.0));
}

TEST(MaskedMean, AveragesRealStepsAndIsZeroWithGradWhenAllPadded) {
  auto l = torch::tensor({{1.0f, 2.0f, 3.0f}, {4.0f, 5.0f, 6.0f}}).requires_grad_();
  auto m = torch::tensor({{0.0f, 1.0f, 1.0f}, {0.0f, 0.0f, 1.0f}});
  EXPECT_FLOAT_EQ(MaskedMean(l, m).item<float>(), (2 + 3 + 6) / 3.0f);
  auto zero = MaskedMean(l, torch::zeros({2, 3}));
  EXPECT_EQ(zero.item<float>(), 0.0f);
  zero.backward();  // still part of the graph
  EXPECT_TRUE(AllClose(l.grad(), torch::zeros({2, 3}), 0.0));
  EXPECT_THROW(MaskedMean(l, torch::ones({3, 2})), c10::Error);
}

}  // namespace
}  // namespace plex::models
