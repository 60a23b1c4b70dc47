#include "plex/report/stats.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numeric>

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

std::string FormatValue(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest exact round trip
  return std::string(buf, res.ptr);
}

// One parsed CSV record and its exact bytes in the file.
struct Record {
  std::vector<std::string> cells;
  std::string raw;
  bool complete = false;  // ended by a line break outside quotes
};

std::vector<Record> ParseCsv(const std::string& text) {
  std::vector<Record> out;
  size_t i = 0;
  while (i < text.size()) {
    Record r;
    const size_t start = i;
    std::string cell;
    bool quoted = false;
    for (; i < text.size(); ++i) {
      const char c = text[i];
      if (quoted) {
        if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
          cell += '"';
          ++i;
        } else if (c == '"') {
          quoted = false;
        } else {
          cell += c;
        }
      } else if (c == '"') {
        quoted = true;
      } else if (c == ',') {
        r.cells.push_back(cell);
        cell.clear();
      } else if (c == '\n') {
        r.complete = true;
        ++i;
        break;
      } else if (c != '\r') {
        cell += c;
      }
    }
    r.cells.push_back(cell);
    r.raw = text.substr(start, i - start);
    out.push_back(std::move(r));
  }
  return out;
}

std::string JoinCsv(const std::vector<std::string>& cells) {
  std::string line;
  for (size_t i = 0; i < cells.size(); ++i) line += (i ? "," : "") + CsvField(cells[i]);
  return line + "\n";
}

}  // namespace

std::vector<std::vector<std::string>> ParseCsvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  for (auto& r : ParseCsv(text)) rows.push_back(std::move(r.cells));
  return rows;
}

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

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string ResultsTable::ToCsv() const {
  std::string out = JoinCsv(columns_);
  for (const auto& r : rows_) out += JoinCsv(r);
  return out;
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

// --- CsvLog -----------------------------------------------------------------------------

CsvLog::CsvLog(std::string path, std::vector<std::string> header) : path_(std::move(path)), header_(std::move(header)) {
  if (header_.empty()) throw UserError(path_ + ": a CSV log needs at least one column");
  std::error_code ec;
  const bool exists = std::filesystem::exists(path_, ec) && std::filesystem::file_size(path_, ec) > 0;
  if (!exists) {
    WriteFileAtomic(path_, JoinCsv(header_));
  } else {
    std::vector<Record> recs = ParseCsv(ReadFile(path_));
    if (recs[0].cells != header_) {
      std::string found = recs[0].raw;
      if (!found.empty() && found.back() == '\n') found.pop_back();
      throw UserError(path_ + ": existing metrics log has the header '" + found + "', expected '" +
                      JoinCsv(header_).substr(0, JoinCsv(header_).size() - 1) +
                      "' (a run with other metrics? use another file)");
    }
    if (!recs.back().complete) {
      // a crash mid-row: drop the torn line so the next row does not get glued onto it
      recs.pop_back();
      std::string text;
      for (const auto& r : recs) text += r.raw;
      if (recs.empty()) text = JoinCsv(header_);
      WriteFileAtomic(path_, text);
      if (recs.empty()) recs.push_back({});
    }
    rows_ = static_cast<int>(recs.size()) - 1;
  }
  Open();
}

CsvLog::~CsvLog() {
  if (file_) std::fclose(file_);
}

void CsvLog::Open() {
  file_ = std::fopen(path_.c_str(), "ab");
  if (!file_) throw UserError(path_ + ": cannot open the metrics log for appending");
}

void CsvLog::Row(const std::vector<std::string>& cells) {
  if (cells.size() != header_.size()) {
    throw UserError(path_ + ": a metrics row has " + std::to_string(cells.size()) + " values for " +
                    std::to_string(header_.size()) + " columns");
  }
  const std::string line = JoinCsv(cells);
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0) {
    throw UserError(path_ + ": cannot append to the metrics log (disk full?)");
  }
  ++rows_;
}

void CsvLog::Row(const std::vector<double>& values) {
  std::vector<std::string> cells;
  cells.reserve(values.size());
  for (double v : values) cells.push_back(FormatValue(v));
  Row(cells);
}

int CsvLog::TruncateAfter(const std::string& step_column, double step) {
  const auto col = std::find(header_.begin(), header_.end(), step_column);
  if (col == header_.end()) {
    throw UserError(path_ + ": no column '" + step_column + "' in the metrics log to truncate by");
  }
  const size_t c = col - header_.begin();
  std::fflush(file_);
  const std::vector<Record> recs = ParseCsv(ReadFile(path_));
  std::string text = recs[0].raw;
  int kept = 0;
  for (size_t i = 1; i < recs.size(); ++i) {
    const std::string& cell = c < recs[i].cells.size() ? recs[i].cells[c] : std::string();
    char* end = nullptr;
    const double v = std::strtod(cell.c_str(), &end);
    if (cell.empty() || *end != '\0' || std::isnan(v)) {
      throw UserError(path_ + ": record " + std::to_string(i + 1) + ": '" + step_column + "' is '" + cell +
                      "', not a number");
    }
    if (v <= step) {
      text += recs[i].raw;
      ++kept;
    }
  }
  std::fclose(file_);
  file_ = nullptr;
  WriteFileAtomic(path_, text);
  Open();
  rows_ = kept;
  return kept;
}

void CsvLog::Clear() {
  std::fclose(file_);
  file_ = nullptr;
  WriteFileAtomic(path_, JoinCsv(header_));
  Open();
  rows_ = 0;
}

}  // namespace plex::stats
