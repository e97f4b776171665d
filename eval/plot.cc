#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "common/image/png.h"

namespace aurora::eval {
namespace {

constexpr int kTitleScale = 2;
constexpr int kTextScale = 1;
constexpr int kPadPx = 8;
constexpr int kTickPx = 4;
constexpr double kLineHalfWidthPx = 1.0;
constexpr int kDashOnPx = 6, kDashOffPx = 4;
constexpr int kLegendSamplePx = 24;
constexpr Rgb kInk{40, 40, 40};
constexpr Rgb kFrame{90, 90, 90};
constexpr Rgb kGrid{232, 232, 232};

bool Finite(double v) { return std::isfinite(v); }

// 1, 2 or 5 times a power of ten, near `span` / `target_ticks`.
double NiceStep(double span, double target_ticks) {
  const double raw = span / std::max(target_ticks, 1.0);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / magnitude;
  return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * magnitude;
}

struct Axis {
  AxisRange range;
  double step = 1;
  std::vector<double> ticks;
  std::vector<std::string> labels;
};

// `values` are the finite data; `fixed` wins when given.
Axis ResolveAxis(const std::optional<AxisRange>& fixed, const std::vector<double>& values,
                 double target_ticks) {
  Axis a;
  if (fixed) {
    a.range = *fixed;
    a.step = NiceStep(a.range.max - a.range.min, target_ticks);
  } else {
    double lo = 0, hi = 1;
    if (!values.empty()) {
      const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
      lo = *mn;
      hi = *mx;
      if (!(hi > lo)) {  // one value: a band around it
        const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
        lo -= d;
        hi += d;
      }
    }
    a.step = NiceStep(hi - lo, target_ticks);
    a.range = {std::floor(lo / a.step + 1e-9) * a.step, std::ceil(hi / a.step - 1e-9) * a.step};
  }
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(a.step) + 1e-9)));
  const double k0 = std::ceil(a.range.min / a.step - 1e-9);
  const double k1 = std::floor(a.range.max / a.step + 1e-9);
  for (double k = k0; k <= k1 && a.ticks.size() < 100; ++k) {
    double v = k * a.step;                   // not accumulated: no drift
    if (std::abs(v) < a.step * 1e-6) v = 0;  // no "-0"
    char text[64];
    std::snprintf(text, sizeof(text), "%.*f", decimals, v);
    a.ticks.push_back(v);
    a.labels.emplace_back(text);
  }
  return a;
}

void CheckRange(const std::optional<AxisRange>& r, const char* axis) {
  if (r && !(Finite(r->min) && Finite(r->max) && r->min < r->max)) {
    throw std::invalid_argument(std::string("line plot: the fixed ") + axis +
                                " range must be finite with min < max");
  }
}

void Validate(const PlotSpec& spec, const std::vector<Series>& series) {
  if (spec.width_px < 200 || spec.height_px < 120 || spec.width_px > 8192 ||
      spec.height_px > 8192) {
    throw std::invalid_argument("line plot: size " + std::to_string(spec.width_px) + "x" +
                                std::to_string(spec.height_px) +
                                " is outside 200x120 .. 8192x8192");
  }
  CheckRange(spec.x_range, "x");
  CheckRange(spec.y_range, "y");
  for (const Series& s : series) {
    if (s.x.size() != s.y.size()) {
      throw std::invalid_argument("line plot: series \"" + s.label + "\" has " +
                                  std::to_string(s.x.size()) + " x and " +
                                  std::to_string(s.y.size()) + " y values");
    }
  }
}

bool HasLegend(const PlotSpec& spec, const std::vector<Series>& series) {
  if (!spec.vlines.empty() && !spec.vline_label.empty()) return true;
  return std::any_of(series.begin(), series.end(),
                     [](const Series& s) { return !s.label.empty(); });
}

struct Layout {
  PlotGeometry g;
  Axis x, y;
  int title_top_px = 0, legend_top_px = 0;
};

Layout LayOut(const PlotSpec& spec, const std::vector<Series>& series) {
  Validate(spec, series);
  Layout l;
  const int text_h = TextHeightPx(kTextScale);
  int top = kPadPx;
  l.title_top_px = top;
  if (!spec.title.empty()) top += TextHeightPx(kTitleScale) + kPadPx;
  l.legend_top_px = top;
  if (HasLegend(spec, series)) top += text_h + kPadPx;
  top += kPadPx / 2;  // room for the top tick label's upper half
  const int bottom_margin = kTickPx + 4 + text_h + (spec.x_label.empty() ? 0 : 6 + text_h) + kPadPx;
  l.g.top_px = top;
  l.g.bottom_px = spec.height_px - 1 - bottom_margin;

  std::vector<double> xs, ys;
  for (const Series& s : series) {
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!Finite(s.x[i])) continue;
      xs.push_back(s.x[i]);
      if (Finite(s.y[i])) ys.push_back(s.y[i]);
    }
  }
  for (double v : spec.vlines) {
    if (Finite(v)) xs.push_back(v);
  }
  l.y = ResolveAxis(spec.y_range, ys, (l.g.bottom_px - l.g.top_px) / 50.0);

  int tick_label_w = 0;
  for (const std::string& s : l.y.labels)
    tick_label_w = std::max(tick_label_w, TextWidthPx(s, kTextScale));
  l.g.left_px = kPadPx + (spec.y_label.empty() ? 0 : text_h + 6) + tick_label_w + 4 + kTickPx;
  // The last x tick label is centred on the right edge: leave room for its half.
  l.g.right_px = spec.width_px - 1 - std::max(2 * kPadPx, TextWidthPx("00000", kTextScale) / 2 + 4);
  l.x = ResolveAxis(spec.x_range, xs, (l.g.right_px - l.g.left_px) / 100.0);
  l.g.x_range = l.x.range;
  l.g.y_range = l.y.range;
  return l;
}

// Clips the segment p0-p1 to [x0, x1] x [y0, y1] (Liang-Barsky). False when nothing is left.
bool ClipSegment(double x0, double y0, double x1, double y1, double* px0, double* py0, double* px1,
                 double* py1) {
  const double dx = *px1 - *px0, dy = *py1 - *py0;
  double t0 = 0, t1 = 1;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {*px0 - x0, x1 - *px0, *py0 - y0, y1 - *py0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  const double ax = *px0, ay = *py0;
  *px0 = ax + t0 * dx;
  *py0 = ay + t0 * dy;
  *px1 = ax + t1 * dx;
  *py1 = ay + t1 * dy;
  return true;
}

struct Rect {
  int x0, y0, x1, y1;  // inclusive
};

// An anti-aliased segment of half-width `hw` with round caps, drawn only inside `clip`:
// each pixel's coverage falls off linearly over the last pixel of distance.
void DrawSegment(Canvas* c, const Rect& clip, double ax, double ay, double bx, double by,
                 Rgb colour, double hw) {
  const double m = hw + 2;
  if (!ClipSegment(clip.x0 - m, clip.y0 - m, clip.x1 + m, clip.y1 + m, &ax, &ay, &bx, &by)) return;
  const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
  const int x_lo = std::max(clip.x0, static_cast<int>(std::floor(std::min(ax, bx) - hw - 1)));
  const int x_hi = std::min(clip.x1, static_cast<int>(std::ceil(std::max(ax, bx) + hw + 1)));
  const int y_lo = std::max(clip.y0, static_cast<int>(std::floor(std::min(ay, by) - hw - 1)));
  const int y_hi = std::min(clip.y1, static_cast<int>(std::ceil(std::max(ay, by) + hw + 1)));
  const bool x_major = std::abs(dx) >= std::abs(dy);
  // Along the major axis, only a band of the minor axis around the line can be covered.
  const int u_lo = x_major ? x_lo : y_lo, u_hi = x_major ? x_hi : y_hi;
  const double band = hw + 2;
  for (int u = u_lo; u <= u_hi; ++u) {
    double t = 0;
    if (len2 > 0) t = x_major ? (dx != 0 ? (u - ax) / dx : 0) : (dy != 0 ? (u - ay) / dy : 0);
    t = std::clamp(t, 0.0, 1.0);
    const double centre = x_major ? ay + t * dy : ax + t * dx;
    const int v_lo = std::max(x_major ? y_lo : x_lo, static_cast<int>(std::floor(centre - band)));
    const int v_hi = std::min(x_major ? y_hi : x_hi, static_cast<int>(std::ceil(centre + band)));
    for (int v = v_lo; v <= v_hi; ++v) {
      const double px = x_major ? u : v, py = x_major ? v : u;
      double s = len2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0;
      s = std::clamp(s, 0.0, 1.0);
      const double ex = ax + s * dx - px, ey = ay + s * dy - py;
      const double coverage = hw + 0.5 - std::sqrt(ex * ex + ey * ey);
      if (coverage > 0) c->Blend(static_cast<int>(px), static_cast<int>(py), colour, coverage);
    }
  }
}

void DrawDashedVertical(Canvas* c, int x, int y0, int y1, Rgb colour) {
  for (int y = y0; y <= y1; ++y) {
    if ((y - y0) % (kDashOnPx + kDashOffPx) < kDashOnPx) c->Set(x, y, colour);
  }
}

void DrawSeries(Canvas* c, const PlotGeometry& g, const Series& s) {
  const Rect clip{g.left_px, g.top_px, g.right_px, g.bottom_px};
  const auto ok = [&](size_t i) { return i < s.x.size() && Finite(s.x[i]) && Finite(s.y[i]); };
  for (size_t i = 0; i < s.x.size(); ++i) {
    if (!ok(i)) continue;
    const double xi = g.ColumnOf(s.x[i]), yi = g.RowOf(s.y[i]);
    if (ok(i + 1)) {
      DrawSegment(c, clip, xi, yi, g.ColumnOf(s.x[i + 1]), g.RowOf(s.y[i + 1]), s.colour,
                  kLineHalfWidthPx);
    } else if (i == 0 || !ok(i - 1)) {  // alone between gaps: a dot
      DrawSegment(c, clip, xi, yi, xi, yi, s.colour, kLineHalfWidthPx + 0.5);
    }
  }
}

void DrawLegend(Canvas* c, const Layout& l, const PlotSpec& spec,
                const std::vector<Series>& series) {
  const int text_h = TextHeightPx(kTextScale);
  const int mid = l.legend_top_px + text_h / 2 - 1;
  const Rect all{0, 0, c->width() - 1, c->height() - 1};
  int x = l.g.left_px;
  for (const Series& s : series) {
    if (s.label.empty()) continue;
    DrawSegment(c, all, x, mid, x + kLegendSamplePx, mid, s.colour, kLineHalfWidthPx);
    x += kLegendSamplePx + 6;
    DrawText(c, x, l.legend_top_px, s.label, kInk, kTextScale);
    x += TextWidthPx(s.label, kTextScale) + 18;
  }
  if (!spec.vlines.empty() && !spec.vline_label.empty()) {
    const int sx = x + kLegendSamplePx / 2;
    for (int y = l.legend_top_px - 2; y <= l.legend_top_px + text_h + 1; ++y) {
      if ((y - l.legend_top_px + 2) % 6 < 4) c->Set(sx, y, kPlotVlineGrey);
    }
    DrawText(c, x + kLegendSamplePx + 6, l.legend_top_px, spec.vline_label, kInk, kTextScale);
  }
}

}  // namespace

double PlotGeometry::ColumnOf(double x) const {
  return left_px + (x - x_range.min) / (x_range.max - x_range.min) * (right_px - left_px);
}

double PlotGeometry::RowOf(double y) const {
  return bottom_px - (y - y_range.min) / (y_range.max - y_range.min) * (bottom_px - top_px);
}

PlotGeometry LayOutPlot(const PlotSpec& spec, const std::vector<Series>& series) {
  return LayOut(spec, series).g;
}

Canvas RenderLinePlot(const PlotSpec& spec, const std::vector<Series>& series) {
  const Layout l = LayOut(spec, series);
  const PlotGeometry& g = l.g;
  Canvas c(spec.width_px, spec.height_px, kPlotBackground);
  const int text_h = TextHeightPx(kTextScale);

  // Grid, then the replanning instants, then the data, then the frame over the data's edges.
  for (double t : l.x.ticks) {
    const int x = static_cast<int>(std::lround(g.ColumnOf(t)));
    if (x > g.left_px && x < g.right_px) c.FillRect(x, g.top_px + 1, x + 1, g.bottom_px, kGrid);
  }
  for (double t : l.y.ticks) {
    const int y = static_cast<int>(std::lround(g.RowOf(t)));
    if (y > g.top_px && y < g.bottom_px) c.FillRect(g.left_px + 1, y, g.right_px, y + 1, kGrid);
  }
  for (double t : spec.vlines) {
    if (!Finite(t)) continue;
    const double col = g.ColumnOf(t);
    if (col < g.left_px - 0.5 || col > g.right_px + 0.5) continue;
    DrawDashedVertical(&c, static_cast<int>(std::lround(col)), g.top_px + 1, g.bottom_px - 1,
                       kPlotVlineGrey);
  }
  for (const Series& s : series) DrawSeries(&c, g, s);
  c.FillRect(g.left_px, g.top_px, g.right_px + 1, g.top_px + 1, kFrame);
  c.FillRect(g.left_px, g.bottom_px, g.right_px + 1, g.bottom_px + 1, kFrame);
  c.FillRect(g.left_px, g.top_px, g.left_px + 1, g.bottom_px + 1, kFrame);
  c.FillRect(g.right_px, g.top_px, g.right_px + 1, g.bottom_px + 1, kFrame);

  for (size_t i = 0; i < l.x.ticks.size(); ++i) {
    const int x = static_cast<int>(std::lround(g.ColumnOf(l.x.ticks[i])));
    c.FillRect(x, g.bottom_px + 1, x + 1, g.bottom_px + 1 + kTickPx, kFrame);
    const int w = TextWidthPx(l.x.labels[i], kTextScale);
    DrawText(&c, x - w / 2, g.bottom_px + kTickPx + 4, l.x.labels[i], kInk, kTextScale);
  }
  for (size_t i = 0; i < l.y.ticks.size(); ++i) {
    const int y = static_cast<int>(std::lround(g.RowOf(l.y.ticks[i])));
    c.FillRect(g.left_px - kTickPx, y, g.left_px, y + 1, kFrame);
    const int w = TextWidthPx(l.y.labels[i], kTextScale);
    // Digits occupy the glyphs' upper 7 rows: centre those on the tick.
    DrawText(&c, g.left_px - kTickPx - 4 - w, y - (7 * kTextScale) / 2, l.y.labels[i], kInk,
             kTextScale);
  }
  if (!spec.x_label.empty()) {
    const int w = TextWidthPx(spec.x_label, kTextScale);
    DrawText(&c, (g.left_px + g.right_px - w) / 2, g.bottom_px + kTickPx + 4 + text_h + 6,
             spec.x_label, kInk, kTextScale);
  }
  if (!spec.y_label.empty()) {
    const int w = TextWidthPx(spec.y_label, kTextScale);
    DrawTextUp(&c, kPadPx, (g.top_px + g.bottom_px + w) / 2, spec.y_label, kInk, kTextScale);
  }
  if (!spec.title.empty()) {
    const int w = TextWidthPx(spec.title, kTitleScale);
    DrawText(&c, (spec.width_px - w) / 2, l.title_top_px, spec.title, kInk, kTitleScale);
  }
  DrawLegend(&c, l, spec, series);
  return c;
}

void WriteLinePlotPng(const std::string& path, const PlotSpec& spec,
                      const std::vector<Series>& series) {
  image::WritePngRgb(path, RenderLinePlot(spec, series).image());
}

}  // namespace aurora::eval
