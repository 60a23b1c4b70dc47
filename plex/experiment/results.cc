#include "plex/experiment/results.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/plot.h"
#include "plex/core/stats.h"

namespace plex::experiment {

namespace {

void AddOnce(std::vector<std::string>* v, const std::string& x) {
  if (std::find(v->begin(), v->end(), x) == v->end()) v->push_back(x);
}

// success rates live in [0, 100]: a t interval over two seeds can reach past both ends
stats::Summary Clamp(stats::Summary s) {
  s.ci_low = std::max(0.0, s.ci_low);
  s.ci_high = std::min(100.0, s.ci_high);
  return s;
}

const char* kRunColumns[] = {"task", "condition", "seed", "success", "episodes", "best_iteration", "per_iteration"};

}  // namespace

std::string WriteResults(const std::vector<ResultRow>& rows, const ResultsOptions& o, const std::string& prefix) {
  // every run
  stats::ResultsTable runs({std::begin(kRunColumns), std::end(kRunColumns)});
  for (const auto& r : rows)
    runs.AddRow({r.task, r.condition, std::to_string(r.seed), stats::FormatNumber(r.success, 4), std::to_string(r.episodes),
                 std::to_string(r.best_iteration), r.detail});
  runs.WriteCsv(prefix + "_runs.csv");

  // per task x condition over seeds, in the requested order
  std::vector<std::string> tasks = o.task_order, conds = o.condition_order;
  std::vector<std::string> seen_tasks, seen_conds;
  for (const auto& r : rows) {
    AddOnce(&seen_tasks, r.task);
    AddOnce(&seen_conds, r.condition);
  }
  auto keep = [](std::vector<std::string>& order, const std::vector<std::string>& seen) {
    std::vector<std::string> out;
    for (const auto& x : order)
      if (std::find(seen.begin(), seen.end(), x) != seen.end()) out.push_back(x);
    for (const auto& x : seen) AddOnce(&out, x);
    order = out;
  };
  keep(tasks, seen_tasks);
  keep(conds, seen_conds);
  auto label = [&](const std::string& c) {
    for (size_t i = 0; i < o.condition_order.size() && i < o.condition_labels.size(); ++i)
      if (o.condition_order[i] == c && !o.condition_labels[i].empty()) return o.condition_labels[i];
    return c;
  };
  std::map<std::pair<std::string, std::string>, std::vector<double>> cell;  // success % per seed
  for (const auto& r : rows) cell[{r.task, r.condition}].push_back(100.0 * r.success);

  std::vector<std::string> cols{"task"};
  for (const auto& c : conds) cols.push_back(label(c));
  stats::ResultsTable table(cols), csv({"task", "condition", "seeds", "mean", "ci_low", "ci_high", "stddev"});
  std::vector<plot::BarGroup> groups;
  std::map<std::string, std::vector<double>> task_means;  // condition -> per-task means
  for (const auto& t : tasks) {
    std::vector<std::string> line{t};
    plot::BarGroup g;
    g.label = t;
    for (const auto& c : conds) {
      auto it = cell.find({t, c});
      if (it == cell.end()) {
        line.push_back("-");
        g.values.push_back(NAN);
        g.err_low.push_back(NAN);
        g.err_high.push_back(NAN);
        continue;
      }
      const auto s = Clamp(stats::Summarize(it->second));
      line.push_back(stats::FormatSummary(s) + " (n=" + std::to_string(s.n) + ")");
      csv.AddRow({t, c, std::to_string(s.n), stats::FormatNumber(s.mean, 2), stats::FormatNumber(s.ci_low, 2),
                  stats::FormatNumber(s.ci_high, 2), stats::FormatNumber(s.stddev, 2)});
      g.values.push_back(s.mean);
      g.err_low.push_back(s.ci_low);
      g.err_high.push_back(s.ci_high);
      task_means[c].push_back(s.mean);
    }
    table.AddRow(line);
    groups.push_back(g);
  }
  // the average over tasks: per seed, the mean over tasks; then the interval over seeds
  std::vector<std::string> avg{"**average**"};
  plot::BarGroup ga;
  ga.label = "average";
  for (const auto& c : conds) {
    std::map<uint64_t, std::pair<double, int>> per_seed;
    for (const auto& r : rows)
      if (r.condition == c) per_seed[r.seed].first += 100.0 * r.success, per_seed[r.seed].second += 1;
    std::vector<double> xs;
    for (const auto& [seed, sn] : per_seed)
      if (sn.second == static_cast<int>(tasks.size())) xs.push_back(sn.first / sn.second);
    if (xs.empty()) {
      avg.push_back("-");
      ga.values.push_back(NAN);
      ga.err_low.push_back(NAN);
      ga.err_high.push_back(NAN);
      continue;
    }
    const auto s = Clamp(stats::Summarize(xs));
    avg.push_back("**" + stats::FormatSummary(s) + "**");
    csv.AddRow({"average", c, std::to_string(s.n), stats::FormatNumber(s.mean, 2), stats::FormatNumber(s.ci_low, 2),
                stats::FormatNumber(s.ci_high, 2), stats::FormatNumber(s.stddev, 2)});
    ga.values.push_back(s.mean);
    ga.err_low.push_back(s.ci_low);
    ga.err_high.push_back(s.ci_high);
  }
  if (tasks.size() > 1) {
    table.AddRow(avg);
    groups.push_back(ga);
  }
  csv.WriteCsv(prefix + ".csv");
  const std::string md =
      "Success rate, % (mean over seeds [95% t interval, clipped to 0-100]); the average row averages over tasks "
      "per seed.\n\n" +
                         table.ToMarkdown();
  WriteFileAtomic(prefix + ".md", md);
  if (!groups.empty()) {
    plot::ChartOptions co;
    co.title = o.title;
    co.y_label = "success rate (%)";
    co.y_min = 0;
    co.y_max = 100;
    co.width = std::max(900, 160 * static_cast<int>(groups.size()));
    std::vector<std::string> names;
    for (const auto& c : conds) names.push_back(label(c));
    plot::BarChart(groups, names, co, prefix + ".png");
  }
  return md;
}

std::vector<ResultRow> ReadResultRows(const std::string& path) {
  const auto records = stats::ParseCsvRows(ReadFile(path));
  if (records.empty()) throw UserError(path + ": empty results file");
  std::vector<ResultRow> rows;
  for (size_t n = 2; n <= records.size(); ++n) {  // record 1 is the header
    const auto& f = records[n - 1];
    if (f.size() == 1 && f[0].empty()) continue;
    if (f.size() != std::size(kRunColumns))
      throw UserError(path + ": record " + std::to_string(n) + ": expected " + std::to_string(std::size(kRunColumns)) +
                      " fields, got " + std::to_string(f.size()));
    try {
      rows.push_back({f[0], f[1], std::stoull(f[2]), std::stod(f[3]), std::stoi(f[4]), std::stoi(f[5]), f[6]});
    } catch (const std::exception&) {
      throw UserError(path + ": record " + std::to_string(n) + ": not a number where one is expected");
    }
  }
  return rows;
}

}  // namespace plex::experiment
