#include "plex/report/stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "plex/core/csv.h"
#include "plex/core/error.h"
#include "plex/core/files.h"

namespace plex::stats {
namespace {

// Continued fraction of the incomplete beta function, evaluated with the modified Lentz
// method; converges fast for x < (a + 1) / (a + b + 2).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 1000; ++m) {
    const double m2 = 2.0 * m;
    // even step
    double num = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::abs(d) < kTiny) d = kTiny;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    // odd step
    num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::abs(d) < kTiny) d = kTiny;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kEps) break;
  }
  return h;
}

// P(T <= t) for Student's t with df degrees of freedom.
double StudentTCdf(double t, double df) {
  const double tail = 0.5 * RegularizedIncompleteBeta(df / 2.0, 0.5, df / (df + t * t));
  return t >= 0 ? 1.0 - tail : tail;
}

// Smallest-to-largest search of a monotone `cdf` for p: bracket, then bisect to machine precision.
template <class Cdf>
double InvertCdf(double p, const Cdf& cdf) {
  double lo = 0.0, hi = 1.0;
  while (cdf(hi) < p && hi < 1e300) hi *= 2.0;
  for (int i = 0; i < 2000 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void CheckConfidence(double confidence) {
  if (!(confidence > 0 && confidence < 1)) {
    throw UserError("confidence must be in (0, 1), got " + std::to_string(confidence));
  }
}

// Display width of a UTF-8 string: code points, not bytes (so "±" counts once).
size_t Width(const std::string& s) {
  return std::count_if(s.begin(), s.end(), [](unsigned char c) { return (c & 0xC0) != 0x80; });
}

std::string MarkdownCell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

double RegularizedIncompleteBeta(double a, double b, double x) {
  if (x <= 0) return 0.0;
  if (x >= 1) return 1.0;
  const double log_front = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  // the continued fraction converges on this side; use the symmetry I_x(a,b) = 1 - I_{1-x}(b,a) on the other
  if (x < (a + 1.0) / (a + b + 2.0)) return std::exp(log_front) * BetaContinuedFraction(a, b, x) / a;
  return 1.0 - std::exp(log_front) * BetaContinuedFraction(b, a, 1.0 - x) / b;
}

double StudentTQuantile(double p, double df) {
  if (!(p > 0 && p < 1)) throw UserError("t quantile: p must be in (0, 1), got " + std::to_string(p));
  if (!(df > 0)) throw UserError("t quantile: degrees of freedom must be > 0, got " + std::to_string(df));
  if (p == 0.5) return 0.0;
  if (p < 0.5) return -StudentTQuantile(1.0 - p, df);
  return InvertCdf(p, [df](double t) { return StudentTCdf(t, df); });
}

double NormalQuantile(double p) {
  if (!(p > 0 && p < 1)) throw UserError("normal quantile: p must be in (0, 1), got " + std::to_string(p));
  if (p == 0.5) return 0.0;
  if (p < 0.5) return -NormalQuantile(1.0 - p);
  return InvertCdf(p, [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); });
}

Summary Summarize(const std::vector<double>& xs, double confidence) {
  CheckConfidence(confidence);
  if (xs.empty()) throw UserError("Summarize: no values to summarise");
  Summary s;
  s.n = static_cast<int>(xs.size());
  s.mean = std::accumulate(xs.begin(), xs.end(), 0.0) / s.n;
  s.ci_low = s.ci_high = s.mean;
  if (s.n == 1) return s;
  double ss = 0;
  for (double x : xs) ss += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(ss / (s.n - 1));
  const double half = StudentTQuantile(0.5 + confidence / 2.0, s.n - 1) * s.stddev / std::sqrt(s.n);
  s.ci_low = s.mean - half;
  s.ci_high = s.mean + half;
  return s;
}

Summary SummarizeProportion(int successes, int trials, double confidence) {
  CheckConfidence(confidence);
  if (trials <= 0 || successes < 0 || successes > trials) {
    throw UserError("success rate: " + std::to_string(successes) + " successes in " + std::to_string(trials) +
                    " trials is not a proportion");
  }
  const double n = trials, p = successes / n, z = NormalQuantile(0.5 + confidence / 2.0), z2 = z * z;
  const double denom = 1.0 + z2 / n;
  const double centre = (p + z2 / (2 * n)) / denom;
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom;
  Summary s;
  s.n = trials;
  s.mean = p;
  s.stddev = std::sqrt(p * (1 - p));
  // the interval always holds p: at 0/n (n/n) rounding can leave the lower (upper) end a hair
  // past it, and a chart or a reader that checks containment would then reject it
  s.ci_low = std::min(p, std::max(0.0, centre - half));
  s.ci_high = std::max(p, std::min(1.0, centre + half));
  return s;
}

double SignTestP(int a_wins, int b_wins) {
  if (a_wins < 0 || b_wins < 0)
    throw UserError("sign test: win counts must be >= 0, got " + std::to_string(a_wins) + " and " +
                    std::to_string(b_wins));
  const int m = a_wins + b_wins, k = std::min(a_wins, b_wins);
  if (m == 0 || 2 * k == m) return 1.0;
  // P(X <= k) for X ~ Binomial(m, 1/2) is I_{1/2}(m - k, k + 1)
  return std::min(1.0, 2.0 * RegularizedIncompleteBeta(m - k, k + 1, 0.5));
}

std::vector<double> RegressionFit::Moments() const {
  std::vector<double> m{static_cast<double>(n_)};
  for (const auto* v : {&sse_, &sum_, &sum_sq_}) m.insert(m.end(), v->begin(), v->end());
  return m;
}

void RegressionFit::SetMoments(const std::vector<double>& m) {
  const size_t d = sse_.size();
  if (m.size() != 1 + 3 * d)
    throw UserError("regression fit: " + std::to_string(m.size()) + " moments for " + std::to_string(d) +
                    " dims, expected " + std::to_string(1 + 3 * d));
  n_ = static_cast<int64_t>(std::llround(m[0]));
  for (size_t i = 0; i < d; ++i) {
    sse_[i] = m[1 + i];
    sum_[i] = m[1 + d + i];
    sum_sq_[i] = m[1 + 2 * d + i];
  }
}

void RegressionFit::Add(const float* prediction, const float* target, int dims) {
  if (dims != this->dims())
    throw UserError("regression fit: a sample of " + std::to_string(dims) + " dims, expected " +
                    std::to_string(this->dims()));
  for (int d = 0; d < dims; ++d) {
    const double y = target[d], e = double(prediction[d]) - y;
    sse_[d] += e * e;
    sum_[d] += y;
    sum_sq_[d] += y * y;
  }
  ++n_;
}

namespace {
// sum of squares about the mean, never negative through rounding
double Centred(double sum, double sum_sq, int64_t n) { return std::max(0.0, sum_sq - sum * sum / double(n)); }
}  // namespace

double RegressionFit::mse() const {
  if (n_ == 0 || sse_.empty()) return NAN;
  double s = 0;
  for (double e : sse_) s += e;
  return s / (double(n_) * sse_.size());
}

double RegressionFit::constant_mse() const {
  if (n_ == 0 || sse_.empty()) return NAN;
  double s = 0;
  for (size_t d = 0; d < sse_.size(); ++d) s += Centred(sum_[d], sum_sq_[d], n_);
  return s / (double(n_) * sse_.size());
}

std::vector<double> RegressionFit::r2() const {
  std::vector<double> r(sse_.size(), NAN);
  if (n_ < 2) return r;
  for (size_t d = 0; d < sse_.size(); ++d) {
    const double sst = Centred(sum_[d], sum_sq_[d], n_);
    // targets that do not vary (relative to their size) leave R^2 undefined
    if (sst > 1e-12 * std::max(1.0, sum_sq_[d])) r[d] = 1.0 - sse_[d] / sst;
  }
  return r;
}

double RegressionFit::mean_r2() const {
  double s = 0;
  int k = 0;
  for (double v : r2())
    if (std::isfinite(v)) s += v, ++k;
  return k ? s / k : NAN;
}

Summary Scaled(const Summary& s, double k) {
  Summary out = s;
  out.mean *= k;
  out.stddev *= std::abs(k);
  out.ci_low = std::min(s.ci_low * k, s.ci_high * k);
  out.ci_high = std::max(s.ci_low * k, s.ci_high * k);
  return out;
}

std::string FormatNumber(double v, int decimals) {
  if (std::isnan(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", std::max(0, decimals), v);
  std::string s = buf;
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);  // no "-0.0"
  return s;
}

std::string FormatSummary(const Summary& s, int decimals) {
  return FormatNumber(s.mean, decimals) + " [" + FormatNumber(s.ci_low, decimals) + ", " +
         FormatNumber(s.ci_high, decimals) + "]";
}

// --- ResultsTable -----------------------------------------------------------------------

ResultsTable::ResultsTable(std::vector<std::string> columns) : columns_(std::move(columns)) {
  if (columns_.empty()) throw UserError("a results table needs at least one column");
}

void ResultsTable::AddRow(std::vector<std::string> cells) {
  if (cells.size() != columns_.size()) {
    throw UserError("results table row " + std::to_string(rows_.size() + 1) + " ('" +
                    (cells.empty() ? std::string() : cells[0]) + "') has " + std::to_string(cells.size()) +
                    " cells for " + std::to_string(columns_.size()) + " columns");
  }
  rows_.push_back(std::move(cells));
}

std::string ResultsTable::ToCsv() const {
  CsvWriter csv(columns_);
  for (const auto& r : rows_) csv.Row(r);
  return csv.text();
}

std::string ResultsTable::ToMarkdown() const {
  // escape first, then size each column to its widest cell (at least 3 for the "---" rule)
  std::vector<std::vector<std::string>> cells;
  cells.reserve(rows_.size() + 1);
  cells.push_back(columns_);
  for (const auto& r : rows_) cells.push_back(r);
  std::vector<size_t> width(columns_.size(), 3);
  for (auto& r : cells) {
    for (size_t c = 0; c < r.size(); ++c) {
      r[c] = MarkdownCell(r[c]);
      width[c] = std::max(width[c], Width(r[c]));
    }
  }
  auto line = [&](const std::vector<std::string>& r) {
    std::string s = "|";
    for (size_t c = 0; c < r.size(); ++c) s += " " + r[c] + std::string(width[c] - Width(r[c]), ' ') + " |";
    return s + "\n";
  };
  std::string out = line(cells[0]);
  out += "|";
  for (size_t w : width) out += " " + std::string(w, '-') + " |";
  out += "\n";
  for (size_t i = 1; i < cells.size(); ++i) out += line(cells[i]);
  return out;
}

void ResultsTable::WriteCsv(const std::string& path) const { WriteFileAtomic(path, ToCsv()); }
void ResultsTable::WriteMarkdown(const std::string& path) const { WriteFileAtomic(path, ToMarkdown()); }

}  // namespace plex::stats
