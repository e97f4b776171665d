#pragma once

#include <optional>
#include <string>
#include <vector>

#include "eval/canvas.h"

namespace aurora::eval {

// Line plots for the episode report (report.md): F@5 and q95 of U over rig time, with the
// replanning instants marked. Deterministic: the same input gives the same PNG bytes.
//
// Example (tools/run.cc, with the timeline's t_s / f5_pcd and the plan records' times):
//
//   eval::PlotSpec spec;
//   spec.title = "PCD F@5 over time";
//   spec.x_label = "rig time [s]";
//   spec.y_label = "F@5";
//   spec.y_range = eval::AxisRange{0, 1};
//   spec.vlines = r.plan_t_s;                        // dashed grey, "replanning" in the legend
//   eval::WriteLinePlotPng(out + "/f5.png", spec, {{"PCD F@5", t_s, f5, eval::kPlotBlue}});
//
//   spec.title = "q95 of U over time";               // NaN where U is not known yet:
//   spec.y_label = "q95(U)";                         // the line breaks there
//   spec.y_range.reset();                            // fit the data
//   eval::WriteLinePlotPng(out + "/q95.png", spec, {{"q95(U)", t_s, q95, eval::kPlotRed}});
//
// and in report.md: ![F@5 over time](f5.png).

// A closed data interval [min, max], min < max.
struct AxisRange {
  double min = 0, max = 1;
};

struct Series {
  std::string label;         // in the legend; empty: not listed
  std::vector<double> x, y;  // the same length; joined in the given order
  Rgb colour;
};

struct PlotSpec {
  std::string title, x_label, y_label;
  // nullopt: fit the finite data (x: and the vlines), widened to whole tick steps.
  std::optional<AxisRange> x_range, y_range;
  std::vector<double> vlines;              // x positions, drawn as dashed grey verticals
  std::string vline_label = "replanning";  // their legend entry; empty: none
  int width_px = 800, height_px = 400;
};

// Colours that stay apart on white and for the common colour-vision deficiencies.
constexpr Rgb kPlotBlue{0, 114, 178};
constexpr Rgb kPlotOrange{230, 159, 0};
constexpr Rgb kPlotGreen{0, 158, 115};
constexpr Rgb kPlotRed{213, 94, 0};
constexpr Rgb kPlotPurple{204, 121, 167};
constexpr Rgb kPlotBackground{255, 255, 255};
constexpr Rgb kPlotVlineGrey{140, 140, 140};

// Where the data lands: the resolved ranges and the plot area, in image pixels whose centres
// are at integer coordinates. x_range.min maps to column left_px, x_range.max to right_px,
// y_range.min to row bottom_px, y_range.max to row top_px. Lines are 2 px wide and clipped
// to the area; a point with a non-finite x or y is missing and breaks its line (a point
// with no neighbour is drawn as a dot).
struct PlotGeometry {
  AxisRange x_range, y_range;
  int left_px = 0, right_px = 0, top_px = 0, bottom_px = 0;

  double ColumnOf(double x) const;
  double RowOf(double y) const;
};

// @throws std::invalid_argument for a size outside 200x120 .. 8192x8192, a fixed range that
// is not finite with min < max, or a series whose x and y differ in length (named).
PlotGeometry LayOutPlot(const PlotSpec& spec, const std::vector<Series>& series);

// The plot as an image (LayOutPlot's geometry). Same @throws as LayOutPlot.
Canvas RenderLinePlot(const PlotSpec& spec, const std::vector<Series>& series);

// Writes the plot as an RGB PNG. @throws std::invalid_argument as LayOutPlot;
// image::ImageError (a std::runtime_error) naming `path` when it cannot be written.
void WriteLinePlotPng(const std::string& path, const PlotSpec& spec,
                      const std::vector<Series>& series);

}  // namespace aurora::eval
