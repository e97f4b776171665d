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

namespace {

using aurora::eval::Series;

int Usage(const char* why) {
  std::fprintf(stderr,
               "aurora-render-report-figures: %s\nusage: aurora-render-report-figures --out DIR "
               "[--mesh FILE --object NAME|PATH [--object-size-m S]] [--views 3] [--size-px 320] "
               "[--csv FILE [--vlines T1,T2,...] [--y-range MIN,MAX]]\n",
               why);
  return 2;
}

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

std::vector<double> Numbers(const std::string& list) {
  std::vector<double> out;
  for (const std::string& c : SplitCommas(list)) out.push_back(std::stod(c));
  return out;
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
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--out")
        out = value();
      else if (a == "--mesh")
        mesh_path = value();
      else if (a == "--object")
        object = value();
      else if (a == "--object-size-m")
        object_size_m = std::stod(value());
      else if (a == "--views")
        views = std::stoi(value());
      else if (a == "--size-px")
        size_px = std::stoi(value());
      else if (a == "--csv")
        csv = value();
      else if (a == "--vlines")
        spec.vlines = Numbers(value());
      else if (a == "--y-range") {
        const std::vector<double> r = Numbers(value());
        if (r.size() != 2) throw std::invalid_argument("--y-range takes MIN,MAX");
        spec.y_range = aurora::eval::AxisRange{r[0], r[1]};
      } else {
        throw std::invalid_argument("unknown argument '" + a + "'");
      }
    }
  } catch (const std::exception& e) {
    return Usage(e.what());
  }
  if (out.empty()) return Usage("--out DIR is required");
  if (mesh_path.empty() == !object.empty()) return Usage("--mesh and --object go together");
  if (mesh_path.empty() && csv.empty()) return Usage("nothing to draw: give --mesh or --csv");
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
