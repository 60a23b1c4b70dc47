// Curve results with paired comparisons: the runs are matched on task, demos and seed, a run
// without its partner is left out, and the counts, mean difference and sign test come out
// as computed by hand.
#include "plex/experiment/results.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "plex/core/files.h"
#include "plex/core/stats.h"
#include "tests/temp_dir.h"

namespace plex::experiment {
namespace {

ResultRow MakeRow(const std::string& task, const std::string& cond, uint64_t seed, int demos, double success) {
  ResultRow r;
  r.task = task;
  r.condition = cond;
  r.seed = seed;
  r.demos = demos;
  r.success = success;
  r.episodes = 10;
  r.best_iteration = 1;
  r.detail = "0.00";
  return r;
}

TEST(CurveResults, PairedComparisonsMatchRunsOnTaskDemosAndSeed) {
  plex::testing::TempDir d;
  std::vector<ResultRow> rows;
  // Lift: rel - abs = +20, +20, 0, +30; seed 2 of rel has no abs partner
  const double rel[] = {0.6, 0.3, 0.5, 0.5}, abs_[] = {0.4, 0.1, 0.5, 0.2};
  int k = 0;
  for (uint64_t seed : {0, 1})
    for (int n : {5, 10}) {
      rows.push_back(MakeRow("Lift", "rel", seed, n, rel[k]));
      rows.push_back(MakeRow("Lift", "abs", seed, n, abs_[k]));
      ++k;
    }
  rows.push_back(MakeRow("Lift", "rel", 2, 5, 1.0));
  // Can: one run each way, abs better by 10
  rows.push_back(MakeRow("Can", "rel", 0, 5, 0.1));
  rows.push_back(MakeRow("Can", "abs", 0, 5, 0.2));
  ResultsOptions o;
  o.task_order = {"Lift", "Can"};
  o.condition_order = {"rel", "abs"};
  o.condition_labels = {"relative", "absolute"};
  o.paired = {{"rel", "abs"}, {"rel", "missing"}};
  const std::string prefix = d / "results";
  const std::string md = WriteCurveResults(rows, o, prefix);

  const auto csv = stats::ParseCsvRows(ReadFile(prefix + "_paired.csv"));
  ASSERT_EQ(csv.size(), 4u) << md;  // header, Lift, Can, all; the pair with no runs is left out
  EXPECT_EQ(csv[0][0], "a");
  const std::vector<std::string> lift{"rel", "abs", "Lift", "4", "3", "1", "0", "17.50"};
  EXPECT_TRUE(std::equal(lift.begin(), lift.end(), csv[1].begin())) << md;
  EXPECT_EQ(csv[1][10], stats::FormatNumber(stats::SignTestP(3, 0), 4));  // 0.25
  const std::vector<std::string> can{"rel", "abs", "Can", "1", "0", "0", "1", "-10.00"};
  EXPECT_TRUE(std::equal(can.begin(), can.end(), csv[2].begin())) << md;
  const std::vector<std::string> all{"rel", "abs", "all", "5", "3", "1", "1", "12.00"};
  EXPECT_TRUE(std::equal(all.begin(), all.end(), csv[3].begin())) << md;
  // the interval of the mean difference over Lift's four runs: 17.5 +- t(0.975, 3) sd / 2
  const double sd = stats::Summarize({20, 20, 0, 30}).stddev;
  EXPECT_NEAR(std::stod(csv[1][8]), 17.5 - stats::StudentTQuantile(0.975, 3) * sd / 2, 0.01);

  EXPECT_NE(md.find("**Paired comparisons**"), std::string::npos) << md;
  EXPECT_NE(md.find("relative vs absolute"), std::string::npos) << md;
  EXPECT_EQ(ReadFile(prefix + ".md"), md);

  // without pairs: no section, no file
  o.paired.clear();
  plex::testing::TempDir d2;
  const std::string md2 = WriteCurveResults(rows, o, d2 / "results");
  EXPECT_EQ(md2.find("Paired"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(d2 / "results_paired.csv"));
}

}  // namespace
}  // namespace plex::experiment
