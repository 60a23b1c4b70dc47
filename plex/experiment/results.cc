#include "plex/experiment/results.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "plex/core/csv.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/report/plot.h"
#include "plex/report/stats.h"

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

const char* kRunColumns[] = {"task",           "condition",     "seed",  "success", "episodes",
                             "best_iteration", "per_iteration", "demos", "outcomes"};

void WriteRuns(const std::vector<ResultRow>& rows, const std::string& path) {
  stats::ResultsTable runs({std::begin(kRunColumns), std::end(kRunColumns)});
  for (const auto& r : rows)
    runs.AddRow({r.task, r.condition, std::to_string(r.seed), stats::FormatNumber(r.success, 4),
                 std::to_string(r.episodes), std::to_string(r.best_iteration), r.detail, std::to_string(r.demos),
                 r.outcomes});
  runs.WriteCsv(path);
}

// `order` first (those that occur), then the others in order of appearance.
std::vector<std::string> Ordered(const std::vector<std::string>& order, const std::vector<ResultRow>& rows,
                                 std::string ResultRow::*field) {
  std::vector<std::string> seen, out;
  for (const auto& r : rows) AddOnce(&seen, r.*field);
  for (const auto& x : order)
    if (std::find(seen.begin(), seen.end(), x) != seen.end()) out.push_back(x);
  for (const auto& x : seen) AddOnce(&out, x);
  return out;
}

std::string Label(const ResultsOptions& o, const std::string& c) {
  for (size_t i = 0; i < o.condition_order.size() && i < o.condition_labels.size(); ++i)
    if (o.condition_order[i] == c && !o.condition_labels[i].empty()) return o.condition_labels[i];
  return c;
}

const char* kMdLead = "Success rate, % (mean over seeds [95% t interval, clipped to 0-100])";

// The paired comparisons of `o.paired` over `tasks` and over all of them (Markdown; CSV to
// `csv_path`). A pair of runs is matched on task, demos and seed, so both saw the same
// training demos and the same evaluation episodes; the nested demo subsets make the runs of
// one seed dependent, so the sign test's p is a guide, not an exact level.
std::string PairedSection(const std::vector<ResultRow>& rows, const ResultsOptions& o,
                          const std::vector<std::string>& tasks, const std::string& csv_path) {
  std::map<std::tuple<std::string, std::string, int, uint64_t>, double> at;  // (task, condition, demos, seed) -> %
  for (const auto& r : rows) at[{r.task, r.condition, r.demos, r.seed}] = 100.0 * r.success;
  stats::ResultsTable md(
      {"comparison (a vs b)", "task", "runs", "a better", "ties", "b better", "a - b, points [95% t]", "sign test p"});
  stats::ResultsTable csv(
      {"a", "b", "task", "runs", "a_better", "ties", "b_better", "mean_diff", "ci_low", "ci_high", "sign_test_p"});
  std::vector<std::string> scopes = tasks;
  scopes.push_back("");  // every task
  for (const auto& [a, b] : o.paired) {
    for (const auto& scope : scopes) {
      std::vector<double> diff;
      for (const auto& [key, value] : at) {
        const auto& [task, cond, demos, seed] = key;
        if (cond != a || (!scope.empty() && task != scope)) continue;
        const auto other = at.find({task, b, demos, seed});
        if (other != at.end()) diff.push_back(value - other->second);
      }
      if (diff.empty()) continue;
      const int a_better = std::count_if(diff.begin(), diff.end(), [](double d) { return d > 0; });
      const int b_better = std::count_if(diff.begin(), diff.end(), [](double d) { return d < 0; });
      const int ties = static_cast<int>(diff.size()) - a_better - b_better;
      const auto s = stats::Summarize(diff);
      const double p = stats::SignTestP(a_better, b_better);
      const std::string task = scope.empty() ? "all" : scope;
      md.AddRow({Label(o, a) + " vs " + Label(o, b), scope.empty() ? "**all**" : scope, std::to_string(s.n),
                 std::to_string(a_better), std::to_string(ties), std::to_string(b_better), stats::FormatSummary(s),
                 stats::FormatNumber(p, 3)});
      csv.AddRow({a, b, task, std::to_string(s.n), std::to_string(a_better), std::to_string(ties),
                  std::to_string(b_better), stats::FormatNumber(s.mean, 2), stats::FormatNumber(s.ci_low, 2),
                  stats::FormatNumber(s.ci_high, 2), stats::FormatNumber(p, 4)});
    }
  }
  csv.WriteCsv(csv_path);
  if (md.rows().empty()) return "";
  return "\n**Paired comparisons**: each run of a against b's run on the same task, demos and seed (the same "
         "training demos and evaluation episodes); differences in percentage points, the sign test leaves ties "
         "out. The runs of one seed share nested demo subsets, so p is a guide, not an exact level.\n\n" +
         md.ToMarkdown();
}

const ResultRow* Find(const std::vector<ResultRow>& rows, const std::string& task, const std::string& condition) {
  for (const auto& r : rows)
    if (r.task == task && r.condition == condition) return &r;
  return nullptr;
}

// The paired comparisons of the generalisation experiment (every condition of a seed is
// evaluated on the same episodes): by seed, the difference of the task averages; by episode,
// the difference of the outcomes of the same episodes. Markdown; CSV to `csv_path`.
std::string SeedPairedSection(const std::vector<ResultRow>& rows, const ResultsOptions& o,
                              const std::vector<std::string>& tasks, const std::string& csv_path) {
  std::map<std::tuple<std::string, uint64_t, std::string>, const ResultRow*> at;  // (condition, seed, task)
  for (const auto& r : rows) at[{r.condition, r.seed, r.task}] = &r;
  stats::ResultsTable md({"comparison (a vs b)", "seeds", "a - b by seed, points [95% t]",
                          "seeds a better / ties / b better", "episodes", "a - b by episode, points [95%]", "a / b"});
  stats::ResultsTable csv({"a", "b", "seeds", "seed_mean_diff", "seed_ci_low", "seed_ci_high", "a_better", "ties",
                           "b_better", "episodes", "episode_mean_diff", "episode_ci_low", "episode_ci_high", "mean_a",
                           "mean_b", "ratio"});
  std::set<uint64_t> seeds;
  for (const auto& r : rows) seeds.insert(r.seed);
  for (const auto& [a, b] : o.paired) {
    std::vector<double> by_seed, by_episode;
    double sum_a = 0, sum_b = 0;
    int n_ab = 0;
    for (uint64_t seed : seeds) {
      double d = 0;
      int k = 0;
      for (const auto& t : tasks) {
        auto ra = at.find({a, seed, t}), rb = at.find({b, seed, t});
        if (ra == at.end() || rb == at.end()) continue;
        d += 100.0 * (ra->second->success - rb->second->success);
        sum_a += 100.0 * ra->second->success;
        sum_b += 100.0 * rb->second->success;
        ++k, ++n_ab;
        const std::string &oa = ra->second->outcomes, &ob = rb->second->outcomes;
        if (!oa.empty() && oa.size() == ob.size())
          for (size_t e = 0; e < oa.size(); ++e) by_episode.push_back(100.0 * ((oa[e] == '1') - (ob[e] == '1')));
      }
      // a seed counts only with every task of both conditions: its average is then comparable
      if (k == static_cast<int>(tasks.size()) && k > 0) by_seed.push_back(d / k);
    }
    if (by_seed.empty()) continue;
    const auto s = stats::Summarize(by_seed);
    const int a_better = std::count_if(by_seed.begin(), by_seed.end(), [](double d) { return d > 0; });
    const int b_better = std::count_if(by_seed.begin(), by_seed.end(), [](double d) { return d < 0; });
    const int ties = s.n - a_better - b_better;
    const double mean_a = sum_a / n_ab, mean_b = sum_b / n_ab;
    const double ratio = mean_b > 0 ? mean_a / mean_b : NAN;
    std::string ep = "-", ep_n = "0";
    stats::Summary e{};
    if (!by_episode.empty()) {
      e = stats::Summarize(by_episode);
      ep = stats::FormatSummary(e);
      ep_n = std::to_string(e.n);
    }
    md.AddRow({Label(o, a) + " vs " + Label(o, b), std::to_string(s.n),
               s.n > 1 ? stats::FormatSummary(s) : stats::FormatNumber(s.mean, 1),
               std::to_string(a_better) + " / " + std::to_string(ties) + " / " + std::to_string(b_better), ep_n, ep,
               std::isfinite(ratio) ? stats::FormatNumber(ratio, 2) : (mean_a > 0 ? "inf" : "-")});
    csv.AddRow({a, b, std::to_string(s.n), stats::FormatNumber(s.mean, 2), stats::FormatNumber(s.ci_low, 2),
                stats::FormatNumber(s.ci_high, 2), std::to_string(a_better), std::to_string(ties),
                std::to_string(b_better), ep_n, stats::FormatNumber(e.mean, 2), stats::FormatNumber(e.ci_low, 2),
                stats::FormatNumber(e.ci_high, 2), stats::FormatNumber(mean_a, 2), stats::FormatNumber(mean_b, 2),
                stats::FormatNumber(ratio, 3)});
  }
  csv.WriteCsv(csv_path);
  if (md.rows().empty()) return "";
  return "\n**Paired comparisons** (every condition of a seed is evaluated on the same episodes). By seed: the "
         "difference of the averages over tasks, with the t interval over seeds (the claim's test). By episode: the "
         "difference of the outcomes of the same episode (same task, seed, initial state and goal), with the interval "
         "over episodes; it treats episodes as independent, so with few seeds it is narrower than the truth. a / b: "
         "the ratio of the averages.\n\n" +
         md.ToMarkdown();
}

}  // namespace

std::string ReadOutcomes(const std::string& path) {
  const CsvTable t = ReadCsv(path);
  const auto col = std::find(t.header.begin(), t.header.end(), "success");
  if (col == t.header.end()) throw UserError(path + ": no 'success' column (not an episodes CSV)");
  const size_t c = static_cast<size_t>(col - t.header.begin());
  std::string out;
  for (size_t n = 0; n < t.rows.size(); ++n) {
    const std::string& f = t.rows[n][c];
    if (f != "0" && f != "1") throw UserError(t.Where(n) + ": success must be 0 or 1, not '" + f + "'");
    out += f;
  }
  return out;
}

std::string WriteResults(const std::vector<ResultRow>& rows, const ResultsOptions& o, const std::string& prefix) {
  WriteRuns(rows, prefix + "_runs.csv");

  // per task x condition over seeds, in the requested order
  const std::vector<std::string> tasks = Ordered(o.task_order, rows, &ResultRow::task);
  const std::vector<std::string> conds = Ordered(o.condition_order, rows, &ResultRow::condition);
  auto label = [&](const std::string& c) { return Label(o, c); };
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
      auto s = Clamp(stats::Summarize(it->second));
      std::string n = "n=" + std::to_string(s.n);
      const ResultRow* only = s.n == 1 ? Find(rows, t, c) : nullptr;
      if (only && only->episodes > 0) {
        // one seed: the interval over its episodes (Wilson), so a single run still says how sure it is
        s = stats::Scaled(
            stats::SummarizeProportion(static_cast<int>(std::lround(only->success * only->episodes)), only->episodes),
            100);
        n = "1 seed, " + std::to_string(only->episodes) + " ep.";
      }
      line.push_back(stats::FormatSummary(s) + " (" + n + ")");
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
  std::string md = std::string(kMdLead) +
                   "; with one seed, the Wilson interval over its episodes; the average row averages over tasks per "
                   "seed.\n\n" +
                   table.ToMarkdown();
  if (!o.paired.empty()) md += SeedPairedSection(rows, o, tasks, prefix + "_paired.csv");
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

std::string WriteCurveResults(const std::vector<ResultRow>& rows, const ResultsOptions& o, const std::string& prefix) {
  WriteRuns(rows, prefix + "_runs.csv");
  const std::vector<std::string> tasks = Ordered(o.task_order, rows, &ResultRow::task);
  const std::vector<std::string> conds = Ordered(o.condition_order, rows, &ResultRow::condition);
  std::map<std::tuple<std::string, std::string, int>, std::vector<double>> cell;  // success % per seed
  std::map<std::string, std::set<int>> demos_of;                                  // per task, ascending
  for (const auto& r : rows) {
    cell[{r.task, r.condition, r.demos}].push_back(100.0 * r.success);
    demos_of[r.task].insert(r.demos);
  }
  std::vector<std::string> cols{"task", "demos"};
  for (const auto& c : conds) cols.push_back(Label(o, c));
  stats::ResultsTable table(cols), csv({"task", "condition", "demos", "seeds", "mean", "ci_low", "ci_high", "stddev"});
  std::vector<std::string> panels;
  for (const auto& t : tasks) {
    std::vector<plot::Series> series;
    for (const auto& c : conds) series.push_back({Label(o, c), {}, {}, {}, {}});
    for (int n : demos_of[t]) {
      std::vector<std::string> line{t, std::to_string(n)};
      for (size_t k = 0; k < conds.size(); ++k) {
        auto it = cell.find({t, conds[k], n});
        if (it == cell.end()) {
          line.push_back("-");
          continue;
        }
        const auto s = Clamp(stats::Summarize(it->second));
        line.push_back(stats::FormatSummary(s) + " (n=" + std::to_string(s.n) + ")");
        csv.AddRow({t, conds[k], std::to_string(n), std::to_string(s.n), stats::FormatNumber(s.mean, 2),
                    stats::FormatNumber(s.ci_low, 2), stats::FormatNumber(s.ci_high, 2),
                    stats::FormatNumber(s.stddev, 2)});
        plot::Series& ps = series[k];
        ps.x.push_back(n);
        ps.y.push_back(s.mean);
        // one seed has no interval: NaN ends draw no bar
        ps.y_low.push_back(s.n > 1 ? s.ci_low : NAN);
        ps.y_high.push_back(s.n > 1 ? s.ci_high : NAN);
      }
      table.AddRow(line);
    }
    plot::ChartOptions co;
    co.title = t;
    co.x_label = "target-task demos";
    co.y_label = "success rate (%)";
    co.y_min = 0;
    co.y_max = 100;
    co.width = 640;
    co.height = 420;
    panels.push_back(prefix + "_" + t + ".png");
    plot::LineChart(series, co, panels.back());
  }
  csv.WriteCsv(prefix + ".csv");
  std::string md =
      (o.title.empty() ? "" : "**" + o.title + "**\n\n") + std::string(kMdLead) + ".\n\n" + table.ToMarkdown();
  if (!o.paired.empty()) md += PairedSection(rows, o, tasks, prefix + "_paired.csv");
  WriteFileAtomic(prefix + ".md", md);
  if (!panels.empty()) plot::PanelGrid(panels, 3, prefix + ".png");
  return md;
}

std::vector<ResultRow> ReadResultRows(const std::string& path) {
  const CsvTable t = ReadCsv(path);  // every row as wide as the header, else an error naming its line
  // files written before the demos (outcomes) column existed have the first 7 (8) columns
  const size_t ncols = t.header.size();
  const size_t all = std::size(kRunColumns);
  if (ncols < all - 2 || ncols > all)
    throw UserError(path + ": header has " + std::to_string(ncols) + " fields, expected " + std::to_string(all));
  std::vector<ResultRow> rows;
  for (size_t n = 0; n < t.rows.size(); ++n) {
    const auto& f = t.rows[n];
    try {
      rows.push_back({f[0], f[1], std::stoull(f[2]), std::stod(f[3]), std::stoi(f[4]), std::stoi(f[5]), f[6],
                      ncols >= all - 1 ? std::stoi(f[7]) : 0, ncols == all ? f[8] : ""});
    } catch (const std::exception&) {
      throw UserError(t.Where(n) + ": not a number where one is expected");
    }
  }
  return rows;
}

}  // namespace plex::experiment
