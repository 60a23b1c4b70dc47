#include "plex/report/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "plex/core/error.h"
#include "plex/core/files.h"

namespace plex::plot {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.45, kLabelScale = 0.55, kTitleScale = 0.7, kValueScale = 0.4;
constexpr int kTickLen = 5, kPad = 10, kLegendRow = 20, kSwatch = 24;
const cv::Scalar kInk(40, 40, 40), kGrid(225, 225, 225), kWhite(255, 255, 255);

cv::Scalar Bgr(const Rgb& c) { return cv::Scalar(c.b, c.g, c.r); }

// Width and full height (ascent + descent) of a text line.
cv::Size TextSize(const std::string& s, double scale, int thickness = 1) {
  int baseline = 0;
  cv::Size sz = cv::getTextSize(s, kFont, scale, thickness, &baseline);
  return {sz.width, sz.height + baseline};
}

// Draws `s` with its bounding box's top-left corner at (left, top).
void PutText(cv::Mat3b& img, const std::string& s, int left, int top, double scale, const cv::Scalar& color,
             int thickness = 1) {
  int baseline = 0;
  cv::Size sz = cv::getTextSize(s, kFont, scale, thickness, &baseline);
  cv::putText(img, s, {left, top + sz.height}, kFont, scale, color, thickness, cv::LINE_AA);
}

// Draws `s` turned 90 degrees counter-clockwise (read bottom to top) with its box's top-left at
// (left, top): rendered upright on a white patch, rotated, and darkened onto the canvas.
void PutVertical(cv::Mat3b& img, const std::string& s, int left, int top, double scale) {
  const cv::Size sz = TextSize(s, scale);
  cv::Mat3b patch(sz.height + 2, sz.width + 2, cv::Vec3b(255, 255, 255));
  PutText(patch, s, 1, 1, scale, kInk);
  cv::Mat3b turned;
  cv::rotate(patch, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect where = cv::Rect(left, top, turned.cols, turned.rows) & cv::Rect(0, 0, img.cols, img.rows);
  if (where.empty()) return;
  cv::Mat dst = img(where);
  const cv::Mat src = turned(cv::Rect(where.x - left, where.y - top, where.width, where.height));
  cv::min(dst, src, dst);  // white patch background: keep the darker pixel
}

double NiceStep(double range, int target) {
  const double raw = range / std::max(1, target - 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double nice = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0;
  return nice * mag;
}

std::vector<double> TicksWithStep(double lo, double hi, double step) {
  std::vector<double> ticks;
  const double eps = step * 1e-9;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; k += 1.0) {
    const double t = k * step;
    ticks.push_back(std::abs(t) < eps ? 0.0 : t);  // no "-0"
  }
  return ticks;
}

std::string LinearTickLabel(double v, double step) {
  char buf[48];
  if (step >= 1e6 || step < 1e-4) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  } else {
    const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

std::string LogTickLabel(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// One axis: its range, where its ticks go and what they read.
struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  std::vector<double> ticks;
  std::vector<std::string> labels;
};

// A linear axis over [lo, hi]. With `loose` the range grows to the enclosing ticks (data
// ranges); without, it stays as given (ranges the user asked for).
Axis LinearAxis(double lo, double hi, int target, bool loose) {
  if (!(hi > lo)) {  // one value: give it some room
    const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.5;
    lo -= pad;
    hi += pad;
  }
  Axis a;
  const double step = NiceStep(hi - lo, target);
  if (loose) {
    lo = std::floor(lo / step + 1e-9) * step;
    hi = std::ceil(hi / step - 1e-9) * step;
  }
  a.lo = lo;
  a.hi = hi;
  a.ticks = TicksWithStep(lo, hi, step);
  for (double t : a.ticks) a.labels.push_back(LinearTickLabel(t, step));
  return a;
}

// A log axis over [lo, hi] (both > 0): whole decades when loose, ticks at powers of ten, with
// 2x and 5x ticks when it spans two decades or less.
Axis LogAxis(double lo, double hi, bool loose) {
  Axis a;
  a.log = true;
  double dlo = std::log10(lo), dhi = std::log10(hi);
  if (loose) {
    dlo = std::floor(dlo + 1e-9);
    dhi = std::ceil(dhi - 1e-9);
    if (dhi <= dlo) {
      dlo -= 1;
      dhi += 1;
    }
  } else if (dhi <= dlo) {
    dhi = dlo + 1;
  }
  a.lo = std::pow(10.0, dlo);
  a.hi = std::pow(10.0, dhi);
  const double decades = dhi - dlo;
  const int every = std::max(1, static_cast<int>(std::ceil(decades / 8)));
  for (int d = static_cast<int>(std::floor(dlo)); d <= static_cast<int>(std::ceil(dhi)); ++d) {
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && decades > 2) continue;
      if (m == 1.0 && d % every != 0) continue;
      const double t = m * std::pow(10.0, d);
      if (t < a.lo * (1 - 1e-9) || t > a.hi * (1 + 1e-9)) continue;
      a.ticks.push_back(t);
      a.labels.push_back(LogTickLabel(t));
    }
  }
  return a;
}

// Maps data values to pixel rows / columns of the plot area.
struct Mapper {
  PixelRect r;
  Axis x, y;
  double Col(double v) const { return r.left + (v - x.lo) / (x.hi - x.lo) * (r.right - r.left); }
  double Row(double v) const {
    const double f =
        y.log ? (std::log10(v) - std::log10(y.lo)) / (std::log10(y.hi) - std::log10(y.lo)) : (v - y.lo) / (y.hi - y.lo);
    return r.bottom - f * (r.bottom - r.top);
  }
};

int MaxLabelWidth(const std::vector<std::string>& labels, double scale) {
  int w = 0;
  for (const auto& s : labels) w = std::max(w, TextSize(s, scale).width);
  return w;
}

// `s` cut to `width` pixels, ending in ".." when cut.
std::string Elide(const std::string& s, int width, double scale) {
  if (TextSize(s, scale).width <= width) return s;
  std::string t = s;
  while (!t.empty() && TextSize(t + "..", scale).width > width) t.pop_back();
  return t + "..";
}

// Margins that hold the title, the y tick labels and axis title, and the legend on the right.
struct Frame {
  int top = 0, left = 0, right = 0;  // right: pixels right of the plot area
  int legend_width = 0;
};

Frame MakeFrame(const ChartOptions& o, const Axis& y, const std::vector<std::string>& legend_names) {
  Frame f;
  f.top = kPad + (o.title.empty() ? 0 : TextSize(o.title, kTitleScale, 2).height + kPad);
  f.left = kPad + (o.y_label.empty() ? 0 : TextSize(o.y_label, kLabelScale).height + kPad) +
           MaxLabelWidth(y.labels, kTickScale) + kTickLen + 4;
  const bool any_name = std::any_of(legend_names.begin(), legend_names.end(), [](auto& s) { return !s.empty(); });
  if (any_name) f.legend_width = kSwatch + 8 + std::min(MaxLabelWidth(legend_names, kTickScale), o.width / 4) + 12;
  f.right = kPad + (f.legend_width > 0 ? f.legend_width + kPad : 0);
  return f;
}

void CheckSize(const ChartOptions& o, const std::string& png) {
  if (o.width < 200 || o.height < 150) {
    throw UserError(png + ": chart size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                    " is too small (at least 200x150)");
  }
}

void CheckPlotArea(const PixelRect& r, const std::string& png) {
  if (r.right - r.left < 40 || r.bottom - r.top < 40) {
    throw UserError(png + ": the labels, title and legend leave no room for the plot; make the chart larger");
  }
}

// Title, grid, frame, y ticks and the y axis title.
void DrawFrame(cv::Mat3b& img, const ChartOptions& o, const Mapper& m, bool x_grid) {
  const PixelRect& r = m.r;
  if (!o.title.empty()) {
    const cv::Size sz = TextSize(o.title, kTitleScale, 2);
    PutText(img, o.title, std::max(0, (r.left + r.right - sz.width) / 2), kPad, kTitleScale, kInk, 2);
  }
  for (size_t i = 0; i < m.y.ticks.size(); ++i) {
    const int row = static_cast<int>(std::lround(m.Row(m.y.ticks[i])));
    cv::line(img, {r.left, row}, {r.right, row}, kGrid, 1);
    cv::line(img, {r.left - kTickLen, row}, {r.left, row}, kInk, 1);
    const cv::Size sz = TextSize(m.y.labels[i], kTickScale);
    PutText(img, m.y.labels[i], r.left - kTickLen - 4 - sz.width, row - sz.height / 2, kTickScale, kInk);
  }
  if (x_grid) {
    for (double t : m.x.ticks) {
      const int col = static_cast<int>(std::lround(m.Col(t)));
      cv::line(img, {col, r.top}, {col, r.bottom}, kGrid, 1);
    }
  }
  cv::rectangle(img, cv::Point(r.left, r.top), cv::Point(r.right, r.bottom), kInk, 1);
  if (!o.y_label.empty()) {
    const cv::Size sz = TextSize(o.y_label, kLabelScale);
    PutVertical(img, o.y_label, kPad, std::max(0, (r.top + r.bottom - sz.width) / 2), kLabelScale);
  }
}

void DrawXLabel(cv::Mat3b& img, const ChartOptions& o, const PixelRect& r) {
  if (o.x_label.empty()) return;
  const cv::Size sz = TextSize(o.x_label, kLabelScale);
  PutText(img, o.x_label, std::max(0, (r.left + r.right - sz.width) / 2), img.rows - kPad - sz.height, kLabelScale,
          kInk);
}

// The legend box right of the plot area; `bars` draws filled swatches, else line segments.
PixelRect DrawLegend(cv::Mat3b& img, const std::vector<std::string>& names, const Frame& f, const PixelRect& r,
                     bool bars) {
  if (f.legend_width == 0) return {};
  PixelRect box;
  box.left = r.right + kPad;
  box.right = box.left + f.legend_width;
  box.top = r.top;
  box.bottom = std::min(img.rows - 1, r.top + 6 + kLegendRow * static_cast<int>(names.size()));
  cv::rectangle(img, cv::Point(box.left, box.top), cv::Point(box.right, box.bottom), kInk, 1);
  for (size_t i = 0; i < names.size(); ++i) {
    const int mid = box.top + 3 + kLegendRow * static_cast<int>(i) + kLegendRow / 2;
    if (mid + kLegendRow / 2 > box.bottom + 3) break;  // taller than the picture: drop the rest
    const cv::Scalar c = Bgr(SeriesColor(static_cast<int>(i)));
    const int x0 = box.left + 6;
    if (bars) {
      cv::rectangle(img, cv::Point(x0, mid - 6), cv::Point(x0 + kSwatch - 6, mid + 6), c, cv::FILLED);
    } else {
      cv::line(img, {x0, mid}, {x0 + kSwatch - 6, mid}, c, 3);  // no anti-aliasing: exact colour
    }
    const std::string name = Elide(names[i], box.right - (x0 + kSwatch + 2) - 4, kTickScale);
    const cv::Size sz = TextSize(name, kTickScale);
    PutText(img, name, x0 + kSwatch + 2, mid - sz.height / 2, kTickScale, kInk);
  }
  return box;
}

void WriteImage(const cv::Mat3b& img, const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  if (ext.empty()) throw UserError(path + ": no file extension to pick the image format from (use .png)");
  // encode in memory: cv::imwrite would pick the codec from the temporary name's extension
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(ext, img, bytes)) throw UserError(path + ": OpenCV could not encode a '" + ext + "' image");
  } catch (const cv::Exception& e) {
    throw UserError(path + ": cannot write a '" + ext + "' image (use .png): " + e.what());
  }
  WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

ChartLayout LayoutOf(const Mapper& m, const PixelRect& legend) {
  ChartLayout l;
  l.plot = m.r;
  l.legend = legend;
  l.x_lo = m.x.lo;
  l.x_hi = m.x.hi;
  l.y_lo = m.y.lo;
  l.y_hi = m.y.hi;
  l.log_y = m.y.log;
  return l;
}

// Range of the y axis: from the options where set, else from the data [lo, hi].
Axis YAxis(const ChartOptions& o, double lo, double hi, const std::string& png) {
  const bool fixed_lo = !std::isnan(o.y_min), fixed_hi = !std::isnan(o.y_max);
  if (fixed_lo) lo = o.y_min;
  if (fixed_hi) hi = o.y_max;
  if (fixed_lo && fixed_hi && !(o.y_max > o.y_min)) {
    throw UserError(png + ": y_max (" + std::to_string(o.y_max) + ") must be above y_min (" + std::to_string(o.y_min) +
                    ")");
  }
  if (o.log_y && ((fixed_lo && o.y_min <= 0) || (fixed_hi && o.y_max <= 0))) {
    throw UserError(png + ": a log-scale y axis needs y_min and y_max > 0");
  }
  // one bound fixed at or beyond the far side of the data: give the other one room
  if (fixed_lo && !fixed_hi && !(hi > lo)) hi = o.log_y ? lo * 10 : lo + std::max(1.0, std::abs(lo));
  if (fixed_hi && !fixed_lo && !(hi > lo)) lo = o.log_y ? hi / 10 : hi - std::max(1.0, std::abs(hi));
  const int target = std::max(3, o.height / 70);
  const bool loose = !(fixed_lo && fixed_hi);
  Axis a = o.log_y ? LogAxis(lo, hi, loose) : LinearAxis(lo, hi, target, loose);
  if (fixed_lo) a.lo = lo;
  if (fixed_hi) a.hi = hi;
  if (fixed_lo || fixed_hi) {  // drop ticks a fixed bound cut off
    std::vector<double> t;
    std::vector<std::string> s;
    for (size_t i = 0; i < a.ticks.size(); ++i) {
      if (a.ticks[i] >= a.lo - 1e-9 * std::abs(a.hi - a.lo) && a.ticks[i] <= a.hi + 1e-9 * std::abs(a.hi - a.lo)) {
        t.push_back(a.ticks[i]);
        s.push_back(a.labels[i]);
      }
    }
    a.ticks = t;
    a.labels = s;
  }
  return a;
}

// Greedy word wrap at spaces, '-' and '_' (the break character stays on the upper line).
// Returns false when a single word is wider than `width`.
bool Wrap(const std::string& s, int width, std::vector<std::string>* lines) {
  std::vector<std::string> words;
  std::string cur;
  for (char ch : s) {
    if (ch == ' ') {
      if (!cur.empty()) words.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
      if (ch == '-' || ch == '_') {
        words.push_back(cur);
        cur.clear();
      }
    }
  }
  if (!cur.empty()) words.push_back(cur);
  lines->clear();
  std::string line;
  for (const auto& w : words) {
    if (TextSize(w, kTickScale).width > width) return false;
    const bool glue = !line.empty() && line.back() != '-' && line.back() != '_';
    const std::string joined = line + (glue ? " " : "") + w;
    if (line.empty() || TextSize(joined, kTickScale).width <= width) {
      line = joined;
    } else {
      lines->push_back(line);
      line = w;
    }
  }
  if (!line.empty()) lines->push_back(line);
  return true;
}

}  // namespace

Rgb SeriesColor(int i) {
  static const Rgb kTab10[] = {{31, 119, 180}, {255, 127, 14},  {44, 160, 44},   {214, 39, 40},  {148, 103, 189},
                               {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  if (i >= 0 && i < 10) return kTab10[i];
  // beyond ten: golden-ratio hue steps at fixed saturation and value
  const double h = std::fmod(std::abs(i) * 0.6180339887, 1.0) * 6.0, s = 0.65, v = 0.85;
  const int sector = static_cast<int>(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (sector) {
    case 1:
      r = q, g = v, b = p;
      break;
    case 2:
      r = p, g = v, b = t;
      break;
    case 3:
      r = p, g = q, b = v;
      break;
    case 4:
      r = t, g = p, b = v;
      break;
    case 5:
      r = v, g = p, b = q;
      break;
    default:
      break;
  }
  auto u8 = [](double x) { return static_cast<std::uint8_t>(std::lround(x * 255)); };
  return {u8(r), u8(g), u8(b)};
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!(hi > lo)) return {lo};
  return TicksWithStep(lo, hi, NiceStep(hi - lo, target));
}

ChartLayout LineChart(const std::vector<Series>& series, const ChartOptions& o, const std::string& png) {
  CheckSize(o, png);
  // the drawable points and their range
  double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
  auto drawable = [&](double x, double y) { return std::isfinite(x) && std::isfinite(y) && (!o.log_y || y > 0); };
  std::vector<std::string> names;
  for (const auto& s : series) {
    if (s.x.size() != s.y.size()) {
      throw UserError(png + ": series '" + s.name + "' has " + std::to_string(s.x.size()) + " x values but " +
                      std::to_string(s.y.size()) + " y values");
    }
    const bool bars = !s.y_low.empty() || !s.y_high.empty();
    if (bars && (s.y_low.size() != s.y.size() || s.y_high.size() != s.y.size())) {
      throw UserError(png + ": series '" + s.name + "' has " + std::to_string(s.y_low.size()) + " y_low and " +
                      std::to_string(s.y_high.size()) + " y_high values for " + std::to_string(s.y.size()) +
                      " points (both empty, or one per point)");
    }
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!drawable(s.x[i], s.y[i])) continue;
      xlo = std::min(xlo, s.x[i]);
      xhi = std::max(xhi, s.x[i]);
      ylo = std::min(ylo, s.y[i]);
      yhi = std::max(yhi, s.y[i]);
      if (bars && drawable(s.x[i], s.y_low[i]) && drawable(s.x[i], s.y_high[i])) {
        ylo = std::min(ylo, s.y_low[i]);
        yhi = std::max(yhi, s.y_high[i]);
      }
    }
    names.push_back(s.name);
  }
  if (xlo > xhi) {  // nothing to draw: unit axes
    xlo = 0, xhi = 1;
    ylo = o.log_y ? 0.1 : 0, yhi = 1;
  }

  Mapper m;
  m.y = YAxis(o, ylo, yhi, png);
  const Frame f = MakeFrame(o, m.y, names);
  m.r.left = f.left;
  m.r.right = o.width - 1 - f.right;
  m.x = LinearAxis(xlo, xhi, std::max(3, (m.r.right - m.r.left) / 110), /*loose=*/true);
  const int tick_h = TextSize("0", kTickScale).height;
  m.r.top = f.top;
  m.r.bottom =
      o.height - 1 -
      (kTickLen + 6 + tick_h + kPad + (o.x_label.empty() ? 0 : TextSize(o.x_label, kLabelScale).height + kPad));
  CheckPlotArea(m.r, png);

  cv::Mat3b img(o.height, o.width, cv::Vec3b(255, 255, 255));
  DrawFrame(img, o, m, /*x_grid=*/true);
  for (size_t i = 0; i < m.x.ticks.size(); ++i) {
    const int col = static_cast<int>(std::lround(m.Col(m.x.ticks[i])));
    cv::line(img, {col, m.r.bottom}, {col, m.r.bottom + kTickLen}, kInk, 1);
    const cv::Size sz = TextSize(m.x.labels[i], kTickScale);
    PutText(img, m.x.labels[i], col - sz.width / 2, m.r.bottom + kTickLen + 6, kTickScale, kInk);
  }
  DrawXLabel(img, o, m.r);

  // the curves, clipped to the plot area; NaN points are skipped and their neighbours joined
  const cv::Rect clip(m.r.left, m.r.top, m.r.right - m.r.left + 1, m.r.bottom - m.r.top + 1);
  for (size_t si = 0; si < series.size(); ++si) {
    const Series& s = series[si];
    const cv::Scalar c = Bgr(SeriesColor(static_cast<int>(si)));
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!drawable(s.x[i], s.y[i])) continue;
      // 1/16-pixel fixed point (shift 4) so anti-aliased lines land between pixels correctly
      const double row = std::clamp(m.Row(s.y[i]), -1e5, 1e5);
      pts.emplace_back(static_cast<int>(std::lround(m.Col(s.x[i]) * 16)), static_cast<int>(std::lround(row * 16)));
    }
    if (!s.y_low.empty()) {  // intervals: capped vertical bars, clipped to the plot area
      for (size_t i = 0; i < s.x.size(); ++i) {
        if (!drawable(s.x[i], s.y[i]) || !drawable(s.x[i], s.y_low[i]) || !drawable(s.x[i], s.y_high[i])) continue;
        const int col = static_cast<int>(std::lround(m.Col(s.x[i])));
        auto row = [&](double v) {
          return static_cast<int>(std::lround(std::clamp(m.Row(v), double(m.r.top), double(m.r.bottom))));
        };
        const int lo = row(s.y_low[i]), hi = row(s.y_high[i]);
        cv::line(img, {col, lo}, {col, hi}, c, 1);
        cv::line(img, {col - 4, lo}, {col + 4, lo}, c, 1);
        cv::line(img, {col - 4, hi}, {col + 4, hi}, c, 1);
      }
    }
    if (pts.size() == 1) {
      const cv::Point p(pts[0].x / 16, pts[0].y / 16);
      if (clip.contains(p)) cv::circle(img, p, 3, c, cv::FILLED, cv::LINE_AA);
      continue;
    }
    for (size_t i = 1; i < pts.size(); ++i) {
      cv::Point a = pts[i - 1], b = pts[i];
      if (!cv::clipLine(cv::Rect(clip.x * 16, clip.y * 16, clip.width * 16, clip.height * 16), a, b)) continue;
      cv::line(img, a, b, c, 2, cv::LINE_AA, 4);
    }
  }
  const PixelRect legend = DrawLegend(img, names, f, m.r, /*bars=*/false);
  WriteImage(img, png);
  return LayoutOf(m, legend);
}

void PanelGrid(const std::vector<std::string>& pngs, int columns, const std::string& png) {
  if (pngs.empty()) throw UserError(png + ": a panel grid needs at least one picture");
  if (columns < 1) throw UserError(png + ": a panel grid needs at least one column, got " + std::to_string(columns));
  std::vector<cv::Mat3b> panels;
  int w = 0, h = 0;
  for (const auto& p : pngs) {
    cv::Mat3b img = cv::imread(p, cv::IMREAD_COLOR);
    if (img.empty()) throw UserError(png + ": cannot read panel '" + p + "'");
    w = std::max(w, img.cols);
    h = std::max(h, img.rows);
    panels.push_back(img);
  }
  const int n = static_cast<int>(panels.size()), cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  cv::Mat3b grid(rows * h, cols * w, cv::Vec3b(255, 255, 255));
  for (int i = 0; i < n; ++i)
    panels[i].copyTo(grid(cv::Rect((i % cols) * w, (i / cols) * h, panels[i].cols, panels[i].rows)));
  WriteImage(grid, png);
}

ChartLayout BarChart(const std::vector<BarGroup>& groups, const std::vector<std::string>& series_names,
                     const ChartOptions& o, const std::string& png) {
  CheckSize(o, png);
  if (groups.empty()) throw UserError(png + ": a bar chart needs at least one group");
  if (series_names.empty()) throw UserError(png + ": a bar chart needs at least one series name");
  if (o.log_y) throw UserError(png + ": log_y is for line charts; bars start at 0");
  const size_t ns = series_names.size();
  double lo = 0, hi = 0;  // bars start at 0, so 0 is always in range
  for (const auto& g : groups) {
    const std::string who = png + ": group '" + g.label + "'";
    if (g.values.size() != ns) {
      throw UserError(who + " has " + std::to_string(g.values.size()) + " values for " + std::to_string(ns) +
                      " series");
    }
    if (g.err_low.size() != g.err_high.size() || (!g.err_low.empty() && g.err_low.size() != ns)) {
      throw UserError(who + " has " + std::to_string(g.err_low.size()) + " err_low and " +
                      std::to_string(g.err_high.size()) + " err_high values for " + std::to_string(ns) +
                      " series (both empty, or one per series)");
    }
    for (size_t i = 0; i < ns; ++i) {
      const double v = g.values[i];
      if (std::isnan(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      if (g.err_low.empty() || std::isnan(g.err_low[i]) || std::isnan(g.err_high[i])) continue;
      if (!(g.err_low[i] <= v && v <= g.err_high[i])) {
        throw UserError(who + ", series '" + series_names[i] + "': interval [" + std::to_string(g.err_low[i]) + ", " +
                        std::to_string(g.err_high[i]) + "] does not contain the value " + std::to_string(v) +
                        " (err_low / err_high are the interval's ends, not offsets)");
      }
      lo = std::min(lo, g.err_low[i]);
      hi = std::max(hi, g.err_high[i]);
    }
  }
  if (!(hi > lo)) hi = lo + 1;

  Mapper m;
  m.y = YAxis(o, lo, hi, png);
  const Frame f = MakeFrame(o, m.y, series_names);
  m.r.left = f.left;
  m.r.right = o.width - 1 - f.right;
  m.x.lo = 0;
  m.x.hi = static_cast<double>(groups.size());
  const double gw = static_cast<double>(m.r.right - m.r.left) / groups.size();  // one group's width

  // group labels: wrapped under their group, or all vertical when a word does not fit
  const int label_room = static_cast<int>(gw) - 4;
  std::vector<std::vector<std::string>> wrapped(groups.size());
  bool vertical = false;
  for (size_t g = 0; g < groups.size() && !vertical; ++g) vertical = !Wrap(groups[g].label, label_room, &wrapped[g]);
  const int line_h = TextSize("Ag", kTickScale).height + 2;
  int label_h = 0;
  for (size_t g = 0; g < groups.size(); ++g) {
    label_h = std::max(
        label_h, vertical ? TextSize(groups[g].label, kTickScale).width : line_h * static_cast<int>(wrapped[g].size()));
  }
  if (label_h > o.height / 3) {  // vertical labels longer than a third of the picture: cut
    label_h = o.height / 3;
    for (size_t g = 0; g < groups.size(); ++g) wrapped[g] = {Elide(groups[g].label, label_h, kTickScale)};
  } else if (vertical) {
    for (size_t g = 0; g < groups.size(); ++g) wrapped[g] = {groups[g].label};
  }
  m.r.top = f.top + (o.value_labels ? TextSize("0", kValueScale).height + 4 : 0);
  m.r.bottom =
      o.height - 1 -
      (kTickLen + 4 + label_h + kPad + (o.x_label.empty() ? 0 : TextSize(o.x_label, kLabelScale).height + kPad));
  CheckPlotArea(m.r, png);

  cv::Mat3b img(o.height, o.width, cv::Vec3b(255, 255, 255));
  DrawFrame(img, o, m, /*x_grid=*/false);
  DrawXLabel(img, o, m.r);

  std::vector<std::vector<PixelRect>> bars(groups.size(), std::vector<PixelRect>(ns));
  const double clamp_lo = m.y.lo, clamp_hi = m.y.hi;
  auto row = [&](double v) { return static_cast<int>(std::lround(m.Row(std::clamp(v, clamp_lo, clamp_hi)))); };
  const int base = row(0.0);
  const double bw = 0.8 * gw / ns;  // bars fill 80% of their group
  for (size_t g = 0; g < groups.size(); ++g) {
    const double g0 = m.r.left + g * gw;
    for (size_t i = 0; i < ns; ++i) {
      const double v = groups[g].values[i];
      if (std::isnan(v)) continue;
      PixelRect b;
      b.left = static_cast<int>(std::lround(g0 + 0.1 * gw + i * bw));
      b.right = std::max(b.left, static_cast<int>(std::lround(g0 + 0.1 * gw + (i + 1) * bw)) - (bw > 6 ? 2 : 1));
      b.top = std::min(base, row(v));
      b.bottom = std::max(base, row(v));
      bars[g][i] = b;
      cv::rectangle(img, cv::Point(b.left, b.top), cv::Point(b.right, b.bottom), Bgr(SeriesColor(static_cast<int>(i))),
                    cv::FILLED);
      const int mid = (b.left + b.right) / 2;
      int label_bottom = row(v);
      if (!groups[g].err_low.empty() && !std::isnan(groups[g].err_low[i]) && !std::isnan(groups[g].err_high[i])) {
        const int r_lo = row(groups[g].err_low[i]), r_hi = row(groups[g].err_high[i]);
        const int cap = std::max(2, static_cast<int>(bw / 5));
        cv::line(img, {mid, r_lo}, {mid, r_hi}, kInk, 1);
        cv::line(img, {mid - cap, r_lo}, {mid + cap, r_lo}, kInk, 1);
        cv::line(img, {mid - cap, r_hi}, {mid + cap, r_hi}, kInk, 1);
        label_bottom = std::min(label_bottom, r_hi);
      }
      if (o.value_labels) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.3g", v);
        const cv::Size sz = TextSize(buf, kValueScale);
        PutText(img, buf, mid - sz.width / 2, label_bottom - 3 - sz.height, kValueScale, kInk);
      }
    }
    // the group's label, centred under it
    const int centre = static_cast<int>(std::lround(g0 + gw / 2));
    const int top = m.r.bottom + kTickLen + 4;
    cv::line(img, {centre, m.r.bottom}, {centre, m.r.bottom + kTickLen}, kInk, 1);
    if (vertical) {
      const cv::Size sz = TextSize(wrapped[g][0], kTickScale);
      PutVertical(img, wrapped[g][0], centre - sz.height / 2, top, kTickScale);
    } else {
      for (size_t k = 0; k < wrapped[g].size(); ++k) {
        const cv::Size sz = TextSize(wrapped[g][k], kTickScale);
        PutText(img, wrapped[g][k], centre - sz.width / 2, top + line_h * static_cast<int>(k), kTickScale, kInk);
      }
    }
  }
  const PixelRect legend = DrawLegend(img, series_names, f, m.r, /*bars=*/true);
  WriteImage(img, png);
  ChartLayout out = LayoutOf(m, legend);
  out.bars = std::move(bars);
  return out;
}

}  // namespace plex::plot
