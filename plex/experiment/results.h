// Results of an experiment: one row per (task, condition, seed) success rate, aggregated over
// seeds into mean and 95% interval, written as CSV and Markdown, drawn as a grouped bar
// chart (one group per task, one bar per condition, like the paper's Figure 2) or, over a
// number of demos, as success curves (Figure 3). No torch.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace plex::experiment {

struct ResultRow {
  std::string task;
  std::string condition;
  uint64_t seed = 0;
  double success = 0;  // success rate in [0, 1] (the best iteration's for finetuning)
  int episodes = 0;
  int best_iteration = 0;  // 0: no iterations (zero-shot)
  std::string detail;      // e.g. success per iteration "0.10 0.30 0.25"
  int demos = 0;           // training demos per task (the ablation's |TTD|); 0: not recorded
  std::string outcomes;    // per evaluation episode, in episode order, '1' success / '0' not
                           // (the reported iteration's); "" when not recorded
};

// The outcomes string of an evaluation's episodes CSV (eval::WriteEpisodesCsv: the `success`
// column, in file order). UserError naming the file when it is not such a CSV.
std::string ReadOutcomes(const std::string& episodes_csv);

struct ResultsOptions {
  std::string title;
  std::vector<std::string> task_order;        // groups in this order (default: first seen)
  std::vector<std::string> condition_order;   // bars in this order
  std::vector<std::string> condition_labels;  // legend names, same order ("" = the id)
  // condition pairs (a, b) compared run by run: wherever both ran on the same task, demos and
  // seed, a's success minus b's (WriteCurveResults; pairs with no such runs are left out)
  std::vector<std::pair<std::string, std::string>> paired;
};

// Writes <prefix>_runs.csv (every row), <prefix>.csv and <prefix>.md (per task and condition:
// mean success % over seeds with a 95% t interval, or with one seed the 95% Wilson interval
// over its episodes, plus the average over tasks) and <prefix>.png (the bar chart). With
// `options.paired`, <prefix>.md also gets the paired comparisons (also <prefix>_paired.csv):
// per pair (a, b), the per-seed difference of the task averages with its t interval over
// seeds, wins / ties / losses over seeds, the per-episode difference over the episodes both
// ran (same task, seed and episode: the same initial state and goal) with its interval, and
// the ratio of the averages. Returns the Markdown.
std::string WriteResults(const std::vector<ResultRow>& rows, const ResultsOptions& options, const std::string& prefix);

// Results over a number of demos (the paper's Figure 3): per task, success against `demos`,
// one line per condition with its 95% interval over seeds. Writes <prefix>_runs.csv,
// <prefix>.csv (task, condition, demos: mean and interval), <prefix>.md (one row per task and
// demos count, one column per condition) and <prefix>.png (one panel per task, tiled; the
// panels are kept as <prefix>_<task>.png). With `options.paired`, <prefix>.md also gets the
// paired comparisons (per task and over all tasks: runs, wins each way and ties, the mean
// difference in points with its 95% t interval, the exact sign test) and they are written to
// <prefix>_paired.csv. Returns the Markdown.
std::string WriteCurveResults(const std::vector<ResultRow>& rows, const ResultsOptions& options,
                              const std::string& prefix);

// Reads a <prefix>_runs.csv back (to resume an experiment or redraw its figure).
std::vector<ResultRow> ReadResultRows(const std::string& csv);

}  // namespace plex::experiment
