// Curve results with paired comparisons: the runs are matched on task, demos and seed, a run
// without its partner is left out, and the counts, mean difference and sign test come out
// as computed by hand.
#include "plex/experiment/results.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "plex/core/csv.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/report/stats.h"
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

  const CsvTable t = ReadCsv(prefix + "_paired.csv");
  ASSERT_EQ(t.rows.size(), 3u) << md;  // Lift, Can, all; the pair with no runs is left out
  EXPECT_EQ(t.header[0], "a");
  const auto& csv = t.rows;
  const std::vector<std::string> lift{"rel", "abs", "Lift", "4", "3", "1", "0", "17.50"};
  EXPECT_TRUE(std::equal(lift.begin(), lift.end(), csv[0].begin())) << md;
  EXPECT_EQ(csv[0][10], stats::FormatNumber(stats::SignTestP(3, 0), 4));  // 0.25
  const std::vector<std::string> can{"rel", "abs", "Can", "1", "0", "0", "1", "-10.00"};
  EXPECT_TRUE(std::equal(can.begin(), can.end(), csv[1].begin())) << md;
  const std::vector<std::string> all{"rel", "abs", "all", "5", "3", "1", "1", "12.00"};
  EXPECT_TRUE(std::equal(all.begin(), all.end(), csv[2].begin())) << md;
  // the interval of the mean difference over Lift's four runs: 17.5 +- t(0.975, 3) sd / 2
  const double sd = stats::Summarize({20, 20, 0, 30}).stddev;
  EXPECT_NEAR(std::stod(csv[0][8]), 17.5 - stats::StudentTQuantile(0.975, 3) * sd / 2, 0.01);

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

namespace plex::experiment {
namespace {

// The generalisation table's paired comparisons: per seed the difference of the task
// averages (only seeds with every task of both conditions), per episode the difference of the
// same episodes' outcomes, and the ratio of the averages; one seed gets Wilson intervals.
TEST(Results, SeedPairedComparisonsAndOneSeedIntervals) {
  plex::testing::TempDir d;
  auto row = [](const std::string& task, const std::string& cond, uint64_t seed, const std::string& outcomes) {
    ResultRow r;
    r.task = task;
    r.condition = cond;
    r.seed = seed;
    r.episodes = static_cast<int>(outcomes.size());
    r.outcomes = outcomes;
    r.success = double(std::count(outcomes.begin(), outcomes.end(), '1')) / outcomes.size();
    return r;
  };
  std::vector<ResultRow> rows = {
      // seed 0: plex - ex = (+50 + 0) / 2 = +25; episodes: +1 +1 0 0 | 0 0 0 0
      row("a", "plex", 0, "1110"), row("a", "ex", 0, "0010"), row("b", "plex", 0, "0000"), row("b", "ex", 0, "0000"),
      // seed 1: (+25 + 25) / 2 = +25; episodes +1 0 0 0 | 0 +1 0 0
      row("a", "plex", 1, "1000"), row("a", "ex", 1, "0000"), row("b", "plex", 1, "0101"), row("b", "ex", 1, "0001"),
      // seed 2 lacks task b for ex: left out of the by-seed mean
      row("a", "plex", 2, "1111"), row("a", "ex", 2, "0000"), row("b", "plex", 2, "1111")};
  ResultsOptions o;
  o.task_order = {"a", "b"};
  o.condition_order = {"ex", "plex"};
  o.condition_labels = {"EX", "PLEX"};
  o.paired = {{"plex", "ex"}};
  const std::string md = WriteResults(rows, o, d / "r");
  const CsvTable csv = ReadCsv(d / "r_paired.csv");
  ASSERT_EQ(csv.rows.size(), 1u) << md;
  const auto& f = csv.rows[0];
  EXPECT_EQ(f[0], "plex");
  EXPECT_EQ(f[2], "2");                     // seeds 0 and 1
  EXPECT_DOUBLE_EQ(std::stod(f[3]), 25.0);  // by seed
  EXPECT_EQ(f[6] + f[7] + f[8], "200");     // both seeds favour plex
  EXPECT_EQ(f[9], "20");                    // 5 pairs of 4 matched episodes
  // by episode: +1 +1 0 0, 0 0 0 0, +1 0 0 0, 0 +1 0 0, +1 +1 +1 +1 -> 8 of 20
  EXPECT_DOUBLE_EQ(std::stod(f[10]), 100.0 * 8 / 20);
  EXPECT_NEAR(std::stod(f[15]), (75 + 0 + 25 + 50 + 100) / 5.0 / ((25 + 0 + 0 + 25 + 0) / 5.0), 1e-3);  // ratio
  EXPECT_NE(md.find("PLEX vs EX"), std::string::npos) << md;

  // one seed: the cell's interval is Wilson's over its episodes
  const std::string one = WriteResults({row("a", "plex", 0, "1110000000")}, o, d / "one");
  const auto w = stats::Scaled(stats::SummarizeProportion(3, 10), 100);
  EXPECT_NE(one.find(stats::FormatSummary(w) + " (1 seed, 10 ep.)"), std::string::npos) << one;
  // 0 of n and n of n: the interval starts (ends) exactly at the rate, so the chart accepts it
  for (const char* all : {"0000000000", "1111111111"}) {
    const std::string edge = WriteResults({row("a", "plex", 0, all)}, o, d / "edge");
    EXPECT_NE(edge.find("(1 seed, 10 ep.)"), std::string::npos) << edge;
    EXPECT_TRUE(std::filesystem::exists(d / "edge.png"));
  }
  // outcomes survive the runs file
  const auto back = ReadResultRows(d / "r_runs.csv");
  ASSERT_EQ(back.size(), rows.size());
  EXPECT_EQ(back[5].outcomes, "0000");
  EXPECT_EQ(back[6].outcomes, "0101");
}

TEST(Results, ReadOutcomesNamesABadFile) {
  plex::testing::TempDir d;
  WriteFileAtomic(d / "e.csv", "episode,seed,success,length\n0,5,1,10\n1,6,0,500\n");
  EXPECT_EQ(ReadOutcomes(d / "e.csv"), "10");
  WriteFileAtomic(d / "bad.csv", "episode,seed,length\n0,5,10\n");
  EXPECT_THROW(ReadOutcomes(d / "bad.csv"), UserError);
  WriteFileAtomic(d / "bad2.csv", "episode,success\n0,yes\n");
  EXPECT_THROW(ReadOutcomes(d / "bad2.csv"), UserError);
}

}  // namespace
}  // namespace plex::experiment
