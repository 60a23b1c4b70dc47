// Result statistics and tables, torch-free: means with Student-t confidence intervals over
// seeds, Wilson intervals for one run's success rate, results tables as CSV / Markdown (the
// CSV through plex/core/csv.h, which also reads them back).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace plex::stats {

struct Summary {
  int n = 0;
  double mean = 0, stddev = 0;  // stddev: sample (n - 1) standard deviation; 0 for n = 1
  double ci_low = 0, ci_high = 0;
};

// Mean of `xs` with a two-sided Student-t interval at `confidence` (in (0, 1)) over its n - 1
// degrees of freedom; n = 1 gives a zero-width interval. UserError on no values; a NaN value
// makes the whole summary NaN (filter failed runs out first, and report how many).
Summary Summarize(const std::vector<double>& xs, double confidence = 0.95);

// The success rate successes / trials with a Wilson score interval (sound at 0/n and n/n,
// unlike the normal approximation); stddev is the per-trial sqrt(p (1 - p)).
Summary SummarizeProportion(int successes, int trials, double confidence = 0.95);

// The two-sided exact sign test of paired comparisons with `a_wins` pairs favouring one side
// and `b_wins` the other (ties are left out before calling): the probability, under "either
// side equally likely", of a split at least this uneven. 1 when there are no untied pairs.
double SignTestP(int a_wins, int b_wins);

// How well predictions fit targets in D dimensions, accumulated one sample at a time: the
// MSE, the MSE of the best constant predictor (each dimension's target mean; the floor a
// model that ignores its inputs can reach) and R^2 = 1 - SSE / SST per dimension. A model
// that learned nothing has R^2 of about 0; a perfect one 1. Sums are kept in double, so
// millions of samples are fine.
class RegressionFit {
 public:
  explicit RegressionFit(int dims = 0) : sse_(dims), sum_(dims), sum_sq_(dims) {}
  // One sample of `dims()` predictions and targets (UserError on another size).
  void Add(const float* prediction, const float* target, int dims);
  int dims() const { return static_cast<int>(sse_.size()); }
  int64_t count() const { return n_; }
  double mse() const;              // mean over samples and dimensions; NaN without samples
  double constant_mse() const;     // the same for the per-dimension target mean
  std::vector<double> r2() const;  // per dimension; NaN where the targets do not vary
  double mean_r2() const;          // over the dimensions whose R^2 is defined; NaN if none
  // The sums behind the figures, flat: [count, sse x dims, sum x dims, sum_sq x dims].
  // Fits of several processes merge by adding these element-wise (data-parallel validation).
  std::vector<double> Moments() const;
  // Replaces the sums with `m` (a Moments() layout of this fit's dims; UserError otherwise).
  void SetMoments(const std::vector<double>& m);

 private:
  std::vector<double> sse_, sum_, sum_sq_;
  int64_t n_ = 0;
};

// Every value of `s` times `k` (fractions to percent: Scaled(s, 100)).
Summary Scaled(const Summary& s, double k);

// The p-quantile of Student's t with `df` > 0 degrees of freedom (not necessarily whole).
double StudentTQuantile(double p, double df);
// The p-quantile of the standard normal.
double NormalQuantile(double p);
// The regularised incomplete beta function I_x(a, b).
double RegularizedIncompleteBeta(double a, double b, double x);

// "87.5 [80.1, 93.2]" with `decimals` digits after the point.
std::string FormatSummary(const Summary& s, int decimals = 1);
std::string FormatNumber(double v, int decimals);

// A results table: named columns, rows of cells, written as CSV (plex::CsvWriter: RFC 4180
// quoting) or as a Markdown table with aligned pipes.
class ResultsTable {
 public:
  explicit ResultsTable(std::vector<std::string> columns);

  // UserError naming the row when its cell count is not the column count.
  void AddRow(std::vector<std::string> cells);

  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::vector<std::string>>& rows() const { return rows_; }

  std::string ToCsv() const;
  std::string ToMarkdown() const;
  void WriteCsv(const std::string& path) const;       // atomically
  void WriteMarkdown(const std::string& path) const;  // atomically

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace plex::stats
