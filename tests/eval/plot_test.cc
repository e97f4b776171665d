#include "eval/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "common/image/png.h"

namespace aurora::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr Rgb kRed{255, 0, 0};

std::string TempPng(const std::string& name) {
  return ::testing::TempDir() + "plot_test_" + name + ".png";
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  std::string bytes(static_cast<size_t>(std::max<std::streamoff>(in.tellg(), 0)), '\0');
  in.seekg(0);
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return bytes;
}

Rgb At(const image::Rgb8& img, int x, int y) {
  const uint8_t* p = &img.data[(static_cast<size_t>(y) * img.width + x) * 3];
  return {p[0], p[1], p[2]};
}

// Mostly the series' red, allowing for anti-aliasing against white.
bool Reddish(Rgb c) { return c.r > 200 && c.g < 150 && c.b < 150 && c.g == c.b; }

int CountReddishNear(const image::Rgb8& img, double cx, double cy, int radius) {
  int n = 0;
  for (int y = static_cast<int>(cy) - radius; y <= static_cast<int>(cy) + radius; ++y) {
    for (int x = static_cast<int>(cx) - radius; x <= static_cast<int>(cx) + radius; ++x) {
      if (x >= 0 && y >= 0 && x < img.width && y < img.height && Reddish(At(img, x, y))) ++n;
    }
  }
  return n;
}

double DistanceToSegment(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  double t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy);
  t = std::max(0.0, std::min(1.0, t));
  return std::hypot(ax + t * dx - px, ay + t * dy - py);
}

class PlotTest : public ::testing::Test {
 protected:
  PlotTest() {
    spec_.title = "PCD F@5 over time";
    spec_.x_label = "rig time [s]";
    spec_.y_label = "F@5";
    spec_.x_range = AxisRange{0, 10};
    spec_.y_range = AxisRange{0, 1};
  }
  PlotSpec spec_;
};

TEST_F(PlotTest, WritesAnImageOfTheRequestedSize) {
  const std::string path = TempPng("size");
  WriteLinePlotPng(path, spec_, {{"F@5", {0, 5, 10}, {0.1, 0.5, 0.9}, kRed}});
  const image::Rgb8 img = image::ReadPngRgb(path);
  EXPECT_EQ(img.width, 800);
  EXPECT_EQ(img.height, 400);
  spec_.width_px = 640;
  spec_.height_px = 300;
  WriteLinePlotPng(path, spec_, {});
  const image::Rgb8 small = image::ReadPngRgb(path);
  EXPECT_EQ(small.width, 640);
  EXPECT_EQ(small.height, 300);
}

TEST_F(PlotTest, TheFixedRangesSpanThePlotAreaInsideTheImage) {
  const PlotGeometry g = LayOutPlot(spec_, {});
  EXPECT_EQ(g.x_range.min, 0);
  EXPECT_EQ(g.x_range.max, 10);
  EXPECT_DOUBLE_EQ(g.ColumnOf(0), g.left_px);
  EXPECT_DOUBLE_EQ(g.ColumnOf(10), g.right_px);
  EXPECT_DOUBLE_EQ(g.RowOf(0), g.bottom_px);
  EXPECT_DOUBLE_EQ(g.RowOf(1), g.top_px);
  // Room for the labels on every side, most of the image for the data.
  EXPECT_GT(g.left_px, 20);
  EXPECT_GT(g.top_px, 20);
  EXPECT_LT(g.right_px, 800 - 8);
  EXPECT_LT(g.bottom_px, 400 - 20);
  EXPECT_GT(g.right_px - g.left_px, 600);
  EXPECT_GT(g.bottom_px - g.top_px, 250);
  // The frame is drawn where the geometry says.
  const image::Rgb8 img = RenderLinePlot(spec_, {}).image();
  const int mid_row = (g.top_px + g.bottom_px) / 2;
  EXPECT_LT(At(img, g.left_px, mid_row).r, 128);
  EXPECT_LT(At(img, g.right_px, mid_row).r, 128);
  EXPECT_EQ(At(img, g.left_px + 3, mid_row), kPlotBackground);
}

TEST_F(PlotTest, ARedSeriesPassesThroughItsPointsAndNowhereElse) {
  const std::vector<double> x = {0.5, 2.5, 5, 7.5, 9.5}, y = {0.2, 0.6, 0.8, 0.3, 0.5};
  const std::string path = TempPng("red");
  WriteLinePlotPng(path, spec_, {{"F@5", x, y, kRed}});
  const image::Rgb8 img = image::ReadPngRgb(path);
  const PlotGeometry g = LayOutPlot(spec_, {{"F@5", x, y, kRed}});
  for (size_t i = 0; i < x.size(); ++i) {
    const double cx = g.ColumnOf(x[i]), cy = g.RowOf(y[i]);
    EXPECT_GE(CountReddishNear(img, cx, cy, 1), 3) << "at data point " << i;
    bool full = false;  // the line's core is the series' own colour
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Rgb c =
            At(img, static_cast<int>(std::lround(cx)) + dx, static_cast<int>(std::lround(cy)) + dy);
        full = full || (c.r == 255 && c.g <= 8 && c.b <= 8);
      }
    }
    EXPECT_TRUE(full) << "at data point " << i;
  }
  // Nothing red far from the polyline inside the plot area (the legend is above it).
  int far = 0, near = 0;
  for (int py = g.top_px; py <= g.bottom_px; ++py) {
    for (int px = g.left_px; px <= g.right_px; ++px) {
      if (!Reddish(At(img, px, py))) continue;
      double d = 1e9;
      for (size_t i = 0; i + 1 < x.size(); ++i) {
        d = std::min(d, DistanceToSegment(px, py, g.ColumnOf(x[i]), g.RowOf(y[i]),
                                          g.ColumnOf(x[i + 1]), g.RowOf(y[i + 1])));
      }
      (d > 2.5 ? far : near) += 1;
    }
  }
  EXPECT_EQ(far, 0);
  EXPECT_GT(near, (g.right_px - g.left_px) * 3 / 2);  // a 2 px wide line across the area
  // Below the peak at (5, 0.8), e.g. at (5, 0.2), there is no line.
  EXPECT_EQ(CountReddishNear(img, g.ColumnOf(5), g.RowOf(0.2), 5), 0);
  // The legend's sample of the series is above the plot area.
  int legend = 0;
  for (int py = 0; py < g.top_px; ++py) {
    for (int px = 0; px < img.width; ++px) legend += Reddish(At(img, px, py));
  }
  EXPECT_GT(legend, 20);
}

TEST_F(PlotTest, AReplanningInstantIsADashedGreyColumnAtItsTime) {
  spec_.vlines = {3.7};
  const std::string path = TempPng("vline");
  WriteLinePlotPng(path, spec_, {});
  const image::Rgb8 img = image::ReadPngRgb(path);
  const PlotGeometry g = LayOutPlot(spec_, {});
  const int column = static_cast<int>(std::lround(g.ColumnOf(3.7)));
  const auto grey_rows = [&](int x) {
    int n = 0;
    for (int y = g.top_px + 1; y < g.bottom_px; ++y) n += At(img, x, y) == kPlotVlineGrey;
    return n;
  };
  const int height = g.bottom_px - g.top_px - 1;
  EXPECT_GT(grey_rows(column), height / 2);       // mostly drawn ...
  EXPECT_LT(grey_rows(column), height * 9 / 10);  // ... but dashed
  for (int dx : {-3, -2, 2, 3}) EXPECT_EQ(grey_rows(column + dx), 0) << "at column offset " << dx;
}

TEST_F(PlotTest, AutoRangesFitTheDataAndTheReplanningInstantsOnWholeTicks) {
  spec_.x_range.reset();
  spec_.y_range.reset();
  spec_.vlines = {0, 6, 12, 33};
  const PlotGeometry g =
      LayOutPlot(spec_, {{"q95", {0, 10, 20, 30}, {0.013, 0.02, kNaN, 0.087}, kRed}});
  EXPECT_EQ(g.x_range.min, 0);
  EXPECT_GE(g.x_range.max, 33);
  EXPECT_LE(g.x_range.max, 40);
  EXPECT_LE(g.y_range.min, 0.013);
  EXPECT_GE(g.y_range.max, 0.087);
  EXPECT_GT(g.y_range.min, 0.0);  // not padded all the way down to zero ...
  EXPECT_LT(g.y_range.max, 0.1);  // ... nor up: the data fill most of the height
  // All missing: a default range, and the plot is still drawn.
  const PlotGeometry empty = LayOutPlot(spec_, {{"q95", {0, 1}, {kNaN, kNaN}, kRed}});
  EXPECT_LT(empty.y_range.min, empty.y_range.max);
  EXPECT_NO_THROW(
      WriteLinePlotPng(TempPng("all_nan"), spec_, {{"q95", {0, 1}, {kNaN, kNaN}, kRed}}));
}

TEST_F(PlotTest, AMissingValueBreaksTheLine) {
  const std::vector<double> x = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  std::vector<double> y(x.size(), 0.5);
  y[5] = kNaN;  // between x = 4 and x = 6: no line
  y[8] = kNaN;
  y[10] = kNaN;  // x = 9 stands alone: a dot
  const image::Rgb8 img = RenderLinePlot(spec_, {{"", x, y, kRed}}).image();
  const PlotGeometry g = LayOutPlot(spec_, {});
  const double row = g.RowOf(0.5);
  EXPECT_GT(CountReddishNear(img, g.ColumnOf(3.5), row, 2), 5);  // drawn
  EXPECT_EQ(CountReddishNear(img, g.ColumnOf(5), row, 10), 0);   // the gap
  EXPECT_GT(CountReddishNear(img, g.ColumnOf(6.5), row, 2), 5);  // drawn again
  EXPECT_EQ(CountReddishNear(img, g.ColumnOf(8), row, 10), 0);
  EXPECT_GT(CountReddishNear(img, g.ColumnOf(9), row, 2), 3);  // the lone point
  EXPECT_EQ(CountReddishNear(img, g.ColumnOf(9.6), row, 3), 0);
}

TEST_F(PlotTest, DataOutsideAFixedRangeIsClippedToThePlotArea) {
  const image::Rgb8 img = RenderLinePlot(spec_, {{"", {-5, 5, 15}, {-1, 3, 1e12}, kRed}}).image();
  const PlotGeometry g = LayOutPlot(spec_, {});
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      if (!Reddish(At(img, x, y))) continue;
      EXPECT_TRUE(x >= g.left_px && x <= g.right_px && y >= g.top_px && y <= g.bottom_px)
          << "red at (" << x << ", " << y << ")";
    }
  }
}

TEST_F(PlotTest, TheSameInputGivesTheSameBytes) {
  const std::vector<Series> series = {{"a", {0, 3, 7}, {0.1, 0.9, 0.4}, kPlotBlue},
                                      {"b", {0, 4, 9}, {0.7, 0.2, 0.6}, kPlotOrange}};
  spec_.vlines = {2.5, 6};
  WriteLinePlotPng(TempPng("det1"), spec_, series);
  WriteLinePlotPng(TempPng("det2"), spec_, series);
  const std::string bytes_a = ReadBytes(TempPng("det1")), bytes_b = ReadBytes(TempPng("det2"));
  EXPECT_FALSE(bytes_a.empty());
  EXPECT_EQ(bytes_a, bytes_b);
}

TEST_F(PlotTest, TheTitleIsInkAboveTheLegend) {
  const auto ink_rows_above_area = [&](const PlotSpec& s) {
    const image::Rgb8 img = RenderLinePlot(s, {}).image();
    const PlotGeometry g = LayOutPlot(s, {});
    int n = 0;  // right of the y tick labels (the top one reaches above the area)
    for (int y = 0; y < g.top_px; ++y) {
      for (int x = g.left_px + 1; x < img.width; ++x) n += At(img, x, y).r < 100;
    }
    return n;
  };
  PlotSpec untitled = spec_;
  untitled.title.clear();
  EXPECT_GT(ink_rows_above_area(spec_), 100);
  EXPECT_EQ(ink_rows_above_area(untitled), 0);
}

TEST_F(PlotTest, AnUnwritablePathThrowsNamingIt) {
  const std::string path = "/nonexistent_aurora_dir/f5.png";
  try {
    WriteLinePlotPng(path, spec_, {});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST_F(PlotTest, BadInputThrowsNamingTheSeries) {
  try {
    LayOutPlot(spec_, {{"F@5", {0, 1, 2}, {0.5}, kRed}});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("F@5"), std::string::npos) << e.what();
  }
  spec_.y_range = AxisRange{1, 1};
  EXPECT_THROW(LayOutPlot(spec_, {}), std::invalid_argument);
  spec_.y_range.reset();
  spec_.width_px = 10;
  EXPECT_THROW(LayOutPlot(spec_, {}), std::invalid_argument);
}

}  // namespace
}  // namespace aurora::eval
