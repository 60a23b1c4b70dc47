#include "plex/report/stats.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <random>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "tests/temp_dir.h"

namespace plex::stats {
namespace {

namespace fs = std::filesystem;

class StatsFiles : public ::testing::Test {
 protected:
  std::string Path(const std::string& name) const { return dir_ / name; }
  plex::testing::TempDir dir_;
};

TEST(Stats, StudentTQuantilesMatchTables) {
  EXPECT_NEAR(StudentTQuantile(0.975, 1), 12.7062, 5e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 4), 2.7764, 5e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 9), 2.2622, 5e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 30), 2.0423, 5e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 1e7), 1.9600, 5e-4);
  EXPECT_NEAR(StudentTQuantile(0.95, 9), 1.8331, 5e-4);  // one-sided 95%
  EXPECT_NEAR(StudentTQuantile(0.995, 2), 9.9248, 5e-4);
  EXPECT_DOUBLE_EQ(StudentTQuantile(0.025, 4), -StudentTQuantile(0.975, 4));
  EXPECT_EQ(StudentTQuantile(0.5, 3), 0.0);
  EXPECT_NEAR(NormalQuantile(0.975), 1.959964, 1e-6);
  EXPECT_THROW(StudentTQuantile(1.0, 3), UserError);
  EXPECT_THROW(StudentTQuantile(0.9, 0), UserError);
}

// R^2 is the diagnostic that says whether an executor learned anything: a predictor that
// outputs the targets' mean must score about 0, a perfect one 1, a noisy one 1 - var(noise) /
// var(target), and a constant that misses the mean below 0.
TEST(Stats, RegressionFitScoresConstantPerfectAndNoisyPredictors) {
  std::mt19937 gen(7);
  std::normal_distribution<float> target(0.3f, 2.0f), noise(0.0f, 1.0f);
  const int n = 20000;
  std::vector<std::array<float, 2>> ys(n);
  double m0 = 0, m1 = 0;
  for (auto& y : ys) {
    y = {target(gen), 5.0f * target(gen)};
    m0 += y[0] / n;
    m1 += y[1] / n;
  }
  RegressionFit mean_fit(2), perfect(2), noisy(2), off(2);
  for (const auto& y : ys) {
    const float mean[2] = {float(m0), float(m1)};
    mean_fit.Add(mean, y.data(), 2);
    perfect.Add(y.data(), y.data(), 2);
    const float p[2] = {y[0] + noise(gen), y[1] + noise(gen)};
    noisy.Add(p, y.data(), 2);
    const float c[2] = {float(m0) + 2, float(m1)};
    off.Add(c, y.data(), 2);
  }
  EXPECT_EQ(mean_fit.count(), n);
  for (double r : mean_fit.r2()) EXPECT_NEAR(r, 0.0, 1e-6);
  EXPECT_NEAR(mean_fit.mse(), mean_fit.constant_mse(), 1e-6 * mean_fit.mse());
  EXPECT_NEAR(mean_fit.constant_mse(), (4.0 + 100.0) / 2, 3.0);  // the targets' variances, averaged
  for (double r : perfect.r2()) EXPECT_DOUBLE_EQ(r, 1.0);
  EXPECT_DOUBLE_EQ(perfect.mse(), 0.0);
  const auto r = noisy.r2();
  EXPECT_NEAR(r[0], 1.0 - 1.0 / 4.0, 0.02);
  EXPECT_NEAR(r[1], 1.0 - 1.0 / 100.0, 0.002);
  EXPECT_NEAR(noisy.mse(), 1.0, 0.03);
  EXPECT_NEAR(noisy.mean_r2(), (r[0] + r[1]) / 2, 1e-12);
  EXPECT_NEAR(off.r2()[0], -1.0, 0.05);  // a bias of one standard deviation: 1 - (4 + 4) / 4
  // constant targets leave R^2 undefined; no samples leave everything undefined
  RegressionFit flat(1), empty(3);
  for (int i = 0; i < 10; ++i) {
    const float p = 0.1f * i, y = 1.0f;
    flat.Add(&p, &y, 1);
  }
  EXPECT_TRUE(std::isnan(flat.r2()[0]));
  EXPECT_TRUE(std::isnan(flat.mean_r2()));
  EXPECT_TRUE(std::isnan(empty.mse()));
  const float one[1] = {0};
  EXPECT_THROW(empty.Add(one, one, 1), UserError);
}

// Fits of several processes merge by adding their moments: two halves give the whole.
TEST(Stats, RegressionFitsMergeByTheirMoments) {
  std::mt19937 gen(3);
  std::normal_distribution<float> d(0.5f, 1.5f);
  RegressionFit whole(2), a(2), b(2);
  for (int i = 0; i < 200; ++i) {
    const float p[2] = {d(gen), d(gen)}, y[2] = {d(gen), 2 * d(gen)};
    whole.Add(p, y, 2);
    (i < 70 ? a : b).Add(p, y, 2);
  }
  auto m = a.Moments();
  const auto mb = b.Moments();
  ASSERT_EQ(m.size(), 1u + 3 * 2);
  for (size_t i = 0; i < m.size(); ++i) m[i] += mb[i];
  RegressionFit merged(2);
  merged.SetMoments(m);
  EXPECT_EQ(merged.count(), 200);
  EXPECT_NEAR(merged.mse(), whole.mse(), 1e-12);
  EXPECT_NEAR(merged.constant_mse(), whole.constant_mse(), 1e-12);
  EXPECT_NEAR(merged.mean_r2(), whole.mean_r2(), 1e-12);
  EXPECT_THROW(merged.SetMoments({1, 2, 3}), UserError);
}

TEST(Stats, WilsonIntervalHoldsTheRateAtTheEdges) {
  for (int n : {1, 7, 10, 30, 50, 1000}) {
    const auto none = SummarizeProportion(0, n), all = SummarizeProportion(n, n);
    EXPECT_EQ(none.ci_low, 0.0) << n;
    EXPECT_GT(none.ci_high, 0.0) << n;
    EXPECT_EQ(all.ci_high, 1.0) << n;
    EXPECT_LT(all.ci_low, 1.0) << n;
  }
}

TEST(Stats, IncompleteBetaKnownValues) {
  EXPECT_NEAR(RegularizedIncompleteBeta(2, 3, 0.5), 11.0 / 16.0, 1e-12);  // binomial sum
  EXPECT_NEAR(RegularizedIncompleteBeta(1, 1, 0.3), 0.3, 1e-12);          // uniform
  EXPECT_NEAR(RegularizedIncompleteBeta(0.5, 0.5, 0.5), 0.5, 1e-12);      // symmetric
  EXPECT_EQ(RegularizedIncompleteBeta(2, 2, 0), 0.0);
  EXPECT_EQ(RegularizedIncompleteBeta(2, 2, 1), 1.0);
}

TEST(Stats, SignTestMatchesBinomialSums) {
  EXPECT_NEAR(SignTestP(8, 2), 2.0 * 56.0 / 1024.0, 1e-12);  // 2 P(X <= 2), X ~ B(10, 1/2)
  EXPECT_NEAR(SignTestP(2, 8), SignTestP(8, 2), 1e-15);      // symmetric
  EXPECT_NEAR(SignTestP(6, 0), 2.0 / 64.0, 1e-12);
  EXPECT_NEAR(SignTestP(7, 5), 3172.0 / 4096.0, 1e-12);  // 2 P(X <= 5), X ~ B(12, 1/2)
  EXPECT_EQ(SignTestP(3, 3), 1.0);
  EXPECT_EQ(SignTestP(0, 0), 1.0);
  EXPECT_THROW(SignTestP(-1, 2), UserError);
}

TEST(Stats, SummarizeGivesMeanAndTInterval) {
  const Summary s = Summarize({1, 2, 3, 4, 5});
  EXPECT_EQ(s.n, 5);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_NEAR(s.stddev, std::sqrt(2.5), 1e-12);
  const double half = 2.776445 * std::sqrt(2.5) / std::sqrt(5.0);
  EXPECT_NEAR(s.ci_low, 3.0 - half, 1e-5);
  EXPECT_NEAR(s.ci_high, 3.0 + half, 1e-5);
  // a 90% interval is narrower
  EXPECT_GT(Summarize({1, 2, 3, 4, 5}, 0.9).ci_low, s.ci_low);

  const Summary one = Summarize({0.7});
  EXPECT_EQ(one.n, 1);
  EXPECT_EQ(one.stddev, 0.0);
  EXPECT_EQ(one.ci_low, 0.7);
  EXPECT_EQ(one.ci_high, 0.7);
  EXPECT_THROW(Summarize({}), UserError);
  EXPECT_THROW(Summarize({1, 2}, 1.5), UserError);
}

TEST(Stats, WilsonInterval) {
  const Summary s = SummarizeProportion(5, 10);
  EXPECT_EQ(s.n, 10);
  EXPECT_DOUBLE_EQ(s.mean, 0.5);
  EXPECT_NEAR(s.ci_low, 0.2366, 1e-4);
  EXPECT_NEAR(s.ci_high, 0.7634, 1e-4);
  // sound at the edges, where the normal approximation collapses to a zero-width interval
  const Summary none = SummarizeProportion(0, 10);
  EXPECT_EQ(none.ci_low, 0.0);
  EXPECT_NEAR(none.ci_high, 0.2775, 1e-4);
  const Summary all = SummarizeProportion(10, 10);
  EXPECT_NEAR(all.ci_low, 1.0 - 0.2775, 1e-4);
  EXPECT_EQ(all.ci_high, 1.0);
  EXPECT_THROW(SummarizeProportion(3, 0), UserError);
  EXPECT_THROW(SummarizeProportion(11, 10), UserError);

  const Summary pct = Scaled(s, 100);
  EXPECT_DOUBLE_EQ(pct.mean, 50.0);
  EXPECT_NEAR(pct.ci_high, 76.34, 1e-2);
  EXPECT_EQ(FormatSummary(pct, 1), "50.0 [23.7, 76.3]");
}

TEST(Stats, MarkdownTableIsAligned) {
  ResultsTable t({"method", "success %"});
  t.AddRow({"PLEX", "87.5"});
  t.AddRow({"MLP-BC", "12"});
  EXPECT_EQ(t.ToMarkdown(),
            "| method | success % |\n"
            "| ------ | --------- |\n"
            "| PLEX   | 87.5      |\n"
            "| MLP-BC | 12        |\n");
  // pipes are escaped, short columns still get a three-dash rule, UTF-8 counts by character
  ResultsTable u({"a", "b"});
  u.AddRow({"x|y", "±1"});
  EXPECT_EQ(u.ToMarkdown(),
            "| a    | b   |\n"
            "| ---- | --- |\n"
            "| x\\|y | ±1  |\n");
  try {
    t.AddRow({"DT"});
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("'DT'"), std::string::npos) << e.what();
  }
}

TEST_F(StatsFiles, TableCsvQuotesAndIsWrittenAtomically) {
  ResultsTable t({"task", "note"});
  t.AddRow({"door-lock", "a, \"b\""});
  EXPECT_EQ(t.ToCsv(), "task,note\ndoor-lock,\"a, \"\"b\"\"\"\n");
  t.WriteCsv(Path("sub/results.csv"));
  t.WriteMarkdown(Path("sub/results.md"));
  EXPECT_EQ(ReadFile(Path("sub/results.csv")), t.ToCsv());
  EXPECT_EQ(ReadFile(Path("sub/results.md")), t.ToMarkdown());
  // no temporaries left behind
  EXPECT_EQ(std::distance(fs::directory_iterator(Path("sub")), fs::directory_iterator{}), 2);
}

}  // namespace
}  // namespace plex::stats
