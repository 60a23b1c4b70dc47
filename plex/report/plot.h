// Loss curves and result bar charts as PNG, drawn with OpenCV (no torch, no OpenCV in this
// header). Pictures are written atomically; bad input is a plex::UserError naming the series
// or group at fault.
//
//   plot::Series loss{"train loss", steps, losses};
//   plot::ChartOptions o;
//   o.title = "door-lock"; o.x_label = "step"; o.y_label = "loss"; o.log_y = true;
//   plot::LineChart({loss}, o, "out/loss.png");
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace plex::plot {

struct ChartOptions {
  std::string title, x_label, y_label;
  int width = 900, height = 540;  // pixels, >= 200 x 150
  bool log_y = false;             // line charts only; y <= 0 is then skipped like NaN
  // y range; NaN = from the data (bar charts always include 0). Set both to 0 and 100 for
  // success rates in %.
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  bool value_labels = false;  // bar charts: print each bar's value above it
};

// One curve. Points with a NaN (or, under log_y, non-positive) coordinate are skipped and the
// line joins their neighbours, so a metric logged every N steps (NaN between) plots as a line.
// A series with one drawable point is a dot; an empty one only gets its legend entry.
// y_low / y_high, when given (one per point), are the ENDS of each point's interval in data
// units; they are drawn as capped vertical bars in the series' colour (NaN: no bar).
struct Series {
  std::string name;
  std::vector<double> x, y;
  std::vector<double> y_low, y_high;
};

// One group of bars (one task), one bar per series (method). err_low / err_high are the ENDS
// of each bar's interval in data units (e.g. stats::Summary::ci_low / ci_high), not offsets
// from the value; leave both empty for no error bars. A NaN value is a missing bar.
struct BarGroup {
  std::string label;
  std::vector<double> values, err_low, err_high;
};

struct PixelRect {
  int left = 0, top = 0, right = 0, bottom = 0;  // inclusive pixel rows / columns
};

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

// The colour of series i: the ten Tableau colours, then evenly spread hues.
Rgb SeriesColor(int i);

// Where things ended up in the picture, for callers that annotate it and for tests.
struct ChartLayout {
  PixelRect plot;                                 // the axes' inner area
  PixelRect legend;                               // empty (all 0) when there is no legend
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;  // axis ranges (y in data units even when log)
  bool log_y = false;
  std::vector<std::vector<PixelRect>> bars;  // bar charts: [group][series]; NaN bars are empty
};

// Writes a line chart to `png` (the file's extension picks the codec: .png, .jpg).
ChartLayout LineChart(const std::vector<Series>& series, const ChartOptions& o, const std::string& png);

// Tiles pictures (e.g. one LineChart per task) into one grid, `columns` wide, in row-major
// order on a white background; cells are as large as the largest picture.
void PanelGrid(const std::vector<std::string>& pngs, int columns, const std::string& png);

// Writes a grouped bar chart: per group a cluster of bars, one per entry of series_names,
// coloured like a legend entry; long group labels are wrapped at spaces, '-' and '_', and
// turned vertical when a word still does not fit under its group.
ChartLayout BarChart(const std::vector<BarGroup>& groups, const std::vector<std::string>& series_names,
                     const ChartOptions& o, const std::string& png);

// Tick values covering [lo, hi] in 1-2-5 steps, about `target` of them (exposed for tests).
std::vector<double> NiceTicks(double lo, double hi, int target);

}  // namespace plex::plot
