// aurora-render-report-figures: the report's figures from files, to look at them or time
// them without running an episode.
//
//   aurora-render-report-figures --out DIR [--mesh FILE --object NAME|PATH [--object-size-m S]]
//       [--views 3] [--size-px 320] [--csv FILE [--vlines T1,T2,...] [--y-range MIN,MAX]]
//
// --mesh: DIR/mesh.png, the mesh (e.g. an episode's mesh.ply) beside the object's truth.
// --csv: DIR/<name>.png, a line plot of columns 2.. over column 1; the first line names the
// columns; an empty cell, "nan" or "null" is a missing value.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common/mesh/mesh_io.h"
#include "common/mesh/object_library.h"
#include "eval/mesh_render.h"
#include "eval/plot.h"
#include "tools/flags.h"

namespace {

using aurora::eval::Series;

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

double Number(const std::string& cell) {
  if (cell.empty() || cell == "nan" || cell == "null")
    return std::numeric_limits<double>::quiet_NaN();
  return std::stod(cell);
}

// @throws std::runtime_error naming the file.
std::vector<Series> ReadCsv(const std::string& path, std::string* x_name) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty");
  const std::vector<std::string> names = SplitCommas(line);
  if (names.size() < 2) throw std::runtime_error(path + ": needs an x column and a series");
  *x_name = names[0];
  const aurora::eval::Rgb colours[] = {aurora::eval::kPlotBlue, aurora::eval::kPlotOrange,
                                       aurora::eval::kPlotGreen, aurora::eval::kPlotRed,
                                       aurora::eval::kPlotPurple};
  std::vector<Series> series;
  for (size_t k = 1; k < names.size(); ++k)
    series.push_back({names[k], {}, {}, colours[(k - 1) % 5]});
  for (int row = 2; std::getline(in, line); ++row) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCommas(line);
    if (cells.size() != names.size()) {
      throw std::runtime_error(path + ":" + std::to_string(row) + ": " +
                               std::to_string(cells.size()) + " cells, " +
                               std::to_string(names.size()) + " expected");
    }
    const double x = Number(cells[0]);
    for (size_t k = 1; k < cells.size(); ++k) {
      series[k - 1].x.push_back(x);
      series[k - 1].y.push_back(Number(cells[k]));
    }
  }
  return series;
}

std::string Stem(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = name.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? name : name.substr(0, dot);
}

}  // namespace

int main(int argc, char** argv) {
  std::string out, mesh_path, object, csv;
  double object_size_m = 0;
  int views = 3, size_px = 320;
  aurora::eval::PlotSpec spec;
  std::vector<double> y_range;
  CLI::App app{
      "The report's figures from files, to look at them or time them without running an "
      "episode.",
      "aurora-render-report-figures"};
  app.add_option("--out", out, "where the PNGs go")->required();
  app.add_option("--mesh", mesh_path, "DIR/mesh.png: this mesh beside the object's truth");
  app.add_option("--object", object, "the object (a built-in name or a mesh file), with --mesh");
  app.add_option("--object-size-m", object_size_m, "largest side of the object (0: its own)")
      ->check(aurora::tools::NonNegative());
  app.add_option("--views", views, "views of the mesh")
      ->check(aurora::tools::Positive())
      ->capture_default_str();
  app.add_option("--size-px", size_px, "each view's size")
      ->check(aurora::tools::Positive())
      ->capture_default_str();
  app.add_option("--csv", csv, "DIR/<name>.png: columns 2.. over column 1");
  app.add_option("--vlines", spec.vlines, "T1,T2,...: vertical lines at these x")->delimiter(',');
  app.add_option("--y-range", y_range, "MIN,MAX")->delimiter(',');
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;
  if (!y_range.empty()) {
    if (y_range.size() != 2) return aurora::tools::UsageError(app, "--y-range takes MIN,MAX");
    spec.y_range = aurora::eval::AxisRange{y_range[0], y_range[1]};
  }
  if (mesh_path.empty() == !object.empty()) {
    return aurora::tools::UsageError(app, "--mesh and --object go together");
  }
  if (mesh_path.empty() && csv.empty()) {
    return aurora::tools::UsageError(app, "nothing to draw: give --mesh or --csv");
  }
  try {
    if (!mesh_path.empty()) {
      const aurora::mesh::TriangleMesh truth = aurora::mesh::MakeObject(object, object_size_m).mesh;
      aurora::mesh::TriangleMesh mesh;
      try {
        mesh = aurora::mesh::LoadMesh(mesh_path);
      } catch (const aurora::mesh::MeshError& e) {  // an empty reconstruction is drawn blank
        std::fprintf(stderr, "aurora-render-report-figures: %s; drawing no mesh\n", e.what());
      }
      const auto start = std::chrono::steady_clock::now();
      aurora::eval::WriteMeshComparisonPng(out + "/mesh.png", mesh, truth, views, size_px);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      std::printf("%s/mesh.png: %zu + %zu triangles, %d views of %d px, %.1f ms\n", out.c_str(),
                  mesh.triangles.size(), truth.triangles.size(), views, size_px, ms);
    }
    if (!csv.empty()) {
      const std::vector<Series> series = ReadCsv(csv, &spec.x_label);
      spec.title = Stem(csv);
      if (series.size() == 1) spec.y_label = series[0].label;
      const std::string png = out + "/" + Stem(csv) + ".png";
      aurora::eval::WriteLinePlotPng(png, spec, series);
      std::printf("%s: %zu series\n", png.c_str(), series.size());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aurora-render-report-figures: %s\n", e.what());
    return 1;
  }
  return 0;
}
