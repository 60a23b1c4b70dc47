#include "plex/report/plot.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "plex/core/error.h"
#include "tests/temp_dir.h"

namespace plex::plot {
namespace {

namespace fs = std::filesystem;

class PlotTest : public ::testing::Test {
 protected:
  std::string Path(const std::string& name) const { return dir_ / name; }
  static cv::Mat3b Read(const std::string& png) {
    cv::Mat3b img = cv::imread(png, cv::IMREAD_COLOR);
    EXPECT_FALSE(img.empty()) << png;
    return img;
  }
  static Rgb At(const cv::Mat3b& img, int row, int col) {
    const cv::Vec3b p = img(row, col);  // BGR
    return {p[2], p[1], p[0]};
  }
  // Pixels of `img` inside `r` whose colour is within `tol` (per channel) of `c`.
  static int CountColor(const cv::Mat3b& img, const PixelRect& r, const Rgb& c, int tol = 0) {
    int n = 0;
    for (int y = r.top; y <= r.bottom; ++y) {
      for (int x = r.left; x <= r.right; ++x) {
        const Rgb p = At(img, y, x);
        n += std::abs(p.r - c.r) <= tol && std::abs(p.g - c.g) <= tol && std::abs(p.b - c.b) <= tol;
      }
    }
    return n;
  }
  plex::testing::TempDir dir_;
};

TEST(Plot, NiceTicksUseOneTwoFiveSteps) {
  EXPECT_EQ(NiceTicks(0, 100, 6), (std::vector<double>{0, 20, 40, 60, 80, 100}));
  EXPECT_EQ(NiceTicks(0, 7, 5), (std::vector<double>{0, 2, 4, 6}));
  const std::vector<double> t = NiceTicks(-0.3, 0.3, 7);
  ASSERT_EQ(t.size(), 7u);
  EXPECT_NEAR(t[0], -0.3, 1e-12);
  EXPECT_EQ(t[3], 0.0);
  EXPECT_NEAR(NiceTicks(1000, 6000, 6)[1] - NiceTicks(1000, 6000, 6)[0], 1000, 1e-9);
}

TEST(Plot, SeriesColorsAreDistinct) {
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < i; ++j) EXPECT_NE(SeriesColor(i), SeriesColor(j)) << i << " vs " << j;
  }
}

TEST_F(PlotTest, LineChartHasTheAskedSizeAndLeavesNoTemporaries) {
  ChartOptions o;
  o.title = "loss";
  o.x_label = "step";
  o.y_label = "MSE";
  Series a{"train", {0, 1, 2, 3}, {1.0, 0.5, 0.3, 0.2}};
  LineChart({a}, o, Path("default.png"));
  EXPECT_EQ(Read(Path("default.png")).size(), cv::Size(900, 540));
  o.width = 400;
  o.height = 300;
  LineChart({a}, o, Path("small.png"));
  EXPECT_EQ(Read(Path("small.png")).size(), cv::Size(400, 300));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_.path()), fs::directory_iterator{}), 2);
}

TEST_F(PlotTest, LineChartLegendAndCurvesCarryTheSeriesColours) {
  ChartOptions o;
  const double nan = std::nan("");
  std::vector<Series> s = {
      {"train", {0, 10, 20, 30, 40}, {2.0, 1.5, nan, 0.8, 0.6}},  // NaN skipped, neighbours joined
      {"val", {0, 20, 40}, {2.2, 1.4, 1.0}},
      {"single", {25}, {1.2}},  // one point: a dot
      {"empty", {}, {}},
  };
  const ChartLayout l = LineChart(s, o, Path("lines.png"));
  const cv::Mat3b img = Read(Path("lines.png"));
  ASSERT_GT(l.legend.right, l.legend.left);
  EXPECT_GT(l.legend.left, l.plot.right);  // legend outside the data
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(CountColor(img, l.legend, SeriesColor(i)), 20) << "legend swatch " << i;
  }
  int ink = 0;  // the names are printed too
  for (int y = l.legend.top; y <= l.legend.bottom; ++y) {
    for (int x = l.legend.left + 32; x < l.legend.right; ++x) ink += At(img, y, x).r < 100;
  }
  EXPECT_GT(ink, 50);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(CountColor(img, l.plot, SeriesColor(i), 40), 0) << "series " << i << " not drawn";
  }
  // the dot sits where (25, 1.2) maps to
  const double col = l.plot.left + (25 - l.x_lo) / (l.x_hi - l.x_lo) * (l.plot.right - l.plot.left);
  const double row = l.plot.bottom - (1.2 - l.y_lo) / (l.y_hi - l.y_lo) * (l.plot.bottom - l.plot.top);
  const PixelRect around{int(col) - 2, int(row) - 2, int(col) + 2, int(row) + 2};
  EXPECT_GT(CountColor(img, around, SeriesColor(2), 40), 4);
}

TEST_F(PlotTest, LogScaleMapsDecadesEvenly) {
  ChartOptions o;
  o.log_y = true;
  const ChartLayout l = LineChart({{"loss", {0, 1, 2, 3}, {0.1, 1, 10, -1}}}, o, Path("log.png"));  // -1 skipped
  EXPECT_NEAR(l.y_lo, 0.1, 1e-12);
  EXPECT_NEAR(l.y_hi, 10, 1e-9);
  EXPECT_TRUE(l.log_y);
  // y = 1 is halfway up: the curve passes the middle row at x = 1
  const cv::Mat3b img = Read(Path("log.png"));
  const int col =
      static_cast<int>(std::lround(l.plot.left + (1 - l.x_lo) / (l.x_hi - l.x_lo) * (l.plot.right - l.plot.left)));
  const int mid = (l.plot.top + l.plot.bottom) / 2;
  EXPECT_GT(CountColor(img, {col - 1, mid - 2, col + 1, mid + 2}, SeriesColor(0), 60), 0);
  o.y_min = 0;
  o.y_max = 10;
  EXPECT_THROW(LineChart({}, o, Path("bad.png")), UserError);
}

TEST_F(PlotTest, BarTopsSitAtTheirValues) {
  ChartOptions o;
  o.y_min = 0;
  o.y_max = 100;
  o.y_label = "success %";
  const std::vector<BarGroup> groups = {{"door-lock", {50, 25}, {}, {}}, {"door-unlock", {100, 0}, {}, {}}};
  const ChartLayout l = BarChart(groups, {"PLEX", "MLP-BC"}, o, Path("bars.png"));
  const cv::Mat3b img = Read(Path("bars.png"));
  ASSERT_EQ(l.bars.size(), 2u);
  auto top_of = [&](int g, int s) {  // first row of the bar's colour, scanning down its middle
    const PixelRect& b = l.bars[g][s];
    const int col = (b.left + b.right) / 2;
    for (int y = 0; y < img.rows; ++y) {
      if (At(img, y, col) == SeriesColor(s)) return y;
    }
    return -1;
  };
  const double h = l.plot.bottom - l.plot.top;
  EXPECT_NEAR(top_of(0, 0), l.plot.bottom - 0.50 * h, 1.0);
  EXPECT_NEAR(top_of(0, 1), l.plot.bottom - 0.25 * h, 1.0);
  EXPECT_NEAR(top_of(1, 0), l.plot.top, 1.0);
  // the two series' bars have different colours, each the legend's
  const PixelRect& b0 = l.bars[0][0];
  const PixelRect& b1 = l.bars[0][1];
  EXPECT_EQ(At(img, b0.bottom - 2, (b0.left + b0.right) / 2), SeriesColor(0));
  EXPECT_EQ(At(img, b1.bottom - 2, (b1.left + b1.right) / 2), SeriesColor(1));
  EXPECT_NE(SeriesColor(0), SeriesColor(1));
  EXPECT_GT(CountColor(img, l.legend, SeriesColor(0)), 50);
  EXPECT_GT(CountColor(img, l.legend, SeriesColor(1)), 50);
}

TEST_F(PlotTest, ErrorBarsSpanTheInterval) {
  ChartOptions o;
  o.y_min = 0;
  o.y_max = 100;
  o.value_labels = true;
  const ChartLayout l = BarChart({{"reach", {60}, {40}, {80}}}, {"PLEX"}, o, Path("err.png"));
  const cv::Mat3b img = Read(Path("err.png"));
  const PixelRect& b = l.bars[0][0];
  const int mid = (b.left + b.right) / 2;
  const double h = l.plot.bottom - l.plot.top;
  const int r80 = static_cast<int>(std::lround(l.plot.bottom - 0.8 * h));
  // dark whisker above the bar, up to 80, and nothing of it above
  EXPECT_LT(At(img, r80 + 3, mid).r, 100);
  EXPECT_LT(At(img, r80, mid + 2).r, 100);  // cap
  EXPECT_EQ(At(img, r80 - 3, mid), (Rgb{255, 255, 255}));
}

TEST_F(PlotTest, LongGroupLabelsTakeMoreRoom) {
  ChartOptions o;
  const ChartLayout short_labels = BarChart({{"a", {1}, {}, {}}, {"b", {2}, {}, {}}}, {"x"}, o, Path("s.png"));
  // ten groups: every word fits under its group, whole names do not, so they wrap
  std::vector<BarGroup> groups;
  for (int i = 0; i < 10; ++i) groups.push_back({"button-press-topdown-wall " + std::to_string(i), {1.0 * i}, {}, {}});
  const ChartLayout wrapped = BarChart(groups, {"x"}, o, Path("w.png"));
  // a word wider than its group: all labels turn vertical, cut at a third of the height
  groups[0].label = "an-extraordinarilylongtasknamethatcannotwrapanywhereatallnotevenonceinthisfigure";
  const ChartLayout vertical = BarChart(groups, {"x"}, o, Path("v.png"));
  const int line = short_labels.plot.bottom - wrapped.plot.bottom;
  EXPECT_GE(line, 2 * 12) << "wrapped labels should take several lines";
  EXPECT_LT(vertical.plot.bottom, wrapped.plot.bottom);
  EXPECT_GE(vertical.plot.bottom, 540 - 540 / 3 - 60);  // the cut keeps the plot area
  EXPECT_EQ(Read(Path("v.png")).size(), cv::Size(900, 540));
}

TEST_F(PlotTest, BadInputIsNamed) {
  ChartOptions o;
  auto message = [&](auto&& f) {
    try {
      f();
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] {
              LineChart({{"val loss", {1, 2, 3}, {1, 2}}}, o, Path("a.png"));
            }).find("'val loss'"),
            std::string::npos);
  EXPECT_NE(message([&] {
              BarChart({{"door-lock", {1}, {}, {}}}, {"PLEX", "DT"}, o, Path("b.png"));
            }).find("'door-lock'"),
            std::string::npos);
  // offsets instead of interval ends are caught
  EXPECT_NE(message([&] {
              BarChart({{"reach", {50}, {5}, {5}}}, {"PLEX"}, o, Path("c.png"));
            }).find("not offsets"),
            std::string::npos);
  EXPECT_NE(message([&] { LineChart({}, o, Path("noext")); }).find("noext"), std::string::npos);
  o.width = 50;
  EXPECT_NE(message([&] { LineChart({}, o, Path("d.png")); }).find("too small"), std::string::npos);
  EXPECT_FALSE(fs::exists(Path("a.png")));
}

TEST_F(PlotTest, LineIntervalsSpanTheirEndsAndPanelsTile) {
  ChartOptions o;
  o.y_min = 0;
  o.y_max = 100;
  const double nan = std::nan("");
  Series s{"PLEX", {0, 10, 20}, {50, 60, 70}, {nan, 30, nan}, {nan, 80, nan}};  // an interval at x = 10 only
  const ChartLayout l = LineChart({s}, o, Path("ci.png"));
  const cv::Mat3b img = Read(Path("ci.png"));
  const int col =
      static_cast<int>(std::lround(l.plot.left + (10 - l.x_lo) / (l.x_hi - l.x_lo) * (l.plot.right - l.plot.left)));
  const double h = l.plot.bottom - l.plot.top;
  auto row = [&](double v) { return static_cast<int>(std::lround(l.plot.bottom - v / 100 * h)); };
  EXPECT_EQ(At(img, row(75), col), SeriesColor(0));              // on the bar, above the curve
  EXPECT_EQ(At(img, row(35), col), SeriesColor(0));              // and below it
  EXPECT_EQ(At(img, row(80), col + 3), SeriesColor(0));          // its cap
  EXPECT_NE(At(img, row(80) - 3, col), SeriesColor(0));          // nothing above the interval
  EXPECT_NE(At(img, row(75), l.plot.left + 2), SeriesColor(0));  // no bar where the ends are NaN
  s.y_high.pop_back();
  EXPECT_THROW(LineChart({s}, o, Path("bad.png")), UserError);

  o.width = 300;
  o.height = 200;
  LineChart({}, o, Path("p1.png"));
  LineChart({}, o, Path("p2.png"));
  LineChart({}, o, Path("p3.png"));
  PanelGrid({Path("p1.png"), Path("p2.png"), Path("p3.png")}, 2, Path("grid.png"));
  EXPECT_EQ(Read(Path("grid.png")).size(), cv::Size(600, 400));
  EXPECT_THROW(PanelGrid({Path("missing.png")}, 2, Path("g2.png")), UserError);
}

}  // namespace
}  // namespace plex::plot
