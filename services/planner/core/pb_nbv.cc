#include "services/planner/core/pb_nbv.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "services/planner/core/grid_strategy.h"

namespace aurora::planner {
namespace {

using Cell = OccupancyGrid::Cell;

struct Ellipsoid {
  Eigen::Vector3d mean_O = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  bool frontier = false;
};

bool IsFrontier(const OccupancyGrid& grid, const Eigen::Vector3i& c) {
  if (grid.at(c) != Cell::kUnknown) return false;
  for (int k = 0; k < 3; ++k) {
    for (int s : {-1, 1}) {
      Eigen::Vector3i q = c;
      q[k] += s;
      if (grid.Contains(q) && grid.at(q) == Cell::kFree) return true;
    }
  }
  return false;
}

// Frontier and occupied cells, one ellipsoid per class and block of block³ cells.
std::vector<Ellipsoid> ClusterCells(const OccupancyGrid& grid, int block) {
  struct Sum {
    int count = 0;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    Eigen::Matrix3d xx = Eigen::Matrix3d::Zero();
  };
  const int nb = (grid.n() + block - 1) / block;
  std::vector<Sum> sums(2 * static_cast<size_t>(nb) * nb * nb);  // [class][block]
  for (int z = 0; z < grid.n(); ++z) {
    for (int y = 0; y < grid.n(); ++y) {
      for (int x = 0; x < grid.n(); ++x) {
        const Eigen::Vector3i c(x, y, z);
        const bool occupied = grid.at(c) == Cell::kOccupied;
        if (!occupied && !IsFrontier(grid, c)) continue;
        const Eigen::Vector3i b = c / block;
        const size_t key = static_cast<size_t>(((occupied ? nb : 0) + b.z()) * nb + b.y()) * nb +
                           static_cast<size_t>(b.x());
        const Eigen::Vector3d p = grid.CellCentre_O(c);
        Sum& s = sums[key];
        ++s.count;
        s.x += p;
        s.xx += p * p.transpose();
      }
    }
  }
  // A cell is a uniform cube of edge h: covariance h²/12 on each axis.
  const double h = grid.cell_size_m();
  const Eigen::Matrix3d cell_cov = (h * h / 12.0) * Eigen::Matrix3d::Identity();
  std::vector<Ellipsoid> out;
  const size_t per_class = sums.size() / 2;
  for (size_t key = 0; key < sums.size(); ++key) {
    const Sum& s = sums[key];
    if (s.count == 0) continue;
    Ellipsoid e;
    e.mean_O = s.x / s.count;
    e.cov = s.xx / s.count - e.mean_O * e.mean_O.transpose() + cell_cov;
    e.frontier = key < per_class;
    out.push_back(e);
  }
  return out;
}

// Per frontier ellipsoid, its visible area in `view` (pixels, depth-rank weighted), added
// into `area` by taking the larger of the stored and the new value.
void ScoreView(const std::vector<Ellipsoid>& ellipsoids, const VirtualView& view, int image_px,
               double sigma, std::vector<double>* area) {
  struct Splat {
    int pixel;
    float depth_m;
    int ellipsoid;
  };
  const double f = 0.5 * image_px / view.tan_half_fov;
  const double c_px = 0.5 * image_px;
  std::vector<Splat> splats;
  for (size_t k = 0; k < ellipsoids.size(); ++k) {
    const Ellipsoid& e = ellipsoids[k];
    const Eigen::Vector3d x = view.R_VO * (e.mean_O - view.c_O);
    if (x.z() <= 1e-6) continue;
    const double u = c_px + f * x.x() / x.z(), v = c_px + f * x.y() / x.z();
    Eigen::Matrix<double, 2, 3> J;
    J << f / x.z(), 0, -f * x.x() / (x.z() * x.z()), 0, f / x.z(), -f * x.y() / (x.z() * x.z());
    const Eigen::Matrix2d S = J * view.R_VO * e.cov * view.R_VO.transpose() * J.transpose();
    if (!(S.determinant() > 0)) continue;
    const Eigen::Matrix2d S_inv = S.inverse();
    const double ru = sigma * std::sqrt(S(0, 0)), rv = sigma * std::sqrt(S(1, 1));
    const int u0 = std::max(0, static_cast<int>(std::floor(u - ru)));
    const int u1 = std::min(image_px - 1, static_cast<int>(std::floor(u + ru)));
    const int v0 = std::max(0, static_cast<int>(std::floor(v - rv)));
    const int v1 = std::min(image_px - 1, static_cast<int>(std::floor(v + rv)));
    for (int pv = v0; pv <= v1; ++pv) {
      for (int pu = u0; pu <= u1; ++pu) {
        const Eigen::Vector2d dp(pu + 0.5 - u, pv + 0.5 - v);
        if (dp.dot(S_inv * dp) > sigma * sigma) continue;
        splats.push_back({pv * image_px + pu, static_cast<float>(x.z()), static_cast<int>(k)});
      }
    }
  }
  std::sort(splats.begin(), splats.end(), [](const Splat& a, const Splat& b) {
    return a.pixel != b.pixel ? a.pixel < b.pixel : a.depth_m < b.depth_m;
  });
  std::vector<double> view_area(ellipsoids.size(), 0.0);
  for (size_t i = 0; i < splats.size();) {
    size_t j = i;
    double weight = 1;  // 0.5^(depth rank)
    bool hidden = false;
    for (; j < splats.size() && splats[j].pixel == splats[i].pixel; ++j) {
      if (hidden) continue;
      const auto k = static_cast<size_t>(splats[j].ellipsoid);
      if (!ellipsoids[k].frontier) {
        hidden = true;
        continue;
      }
      view_area[k] += weight;
      weight *= 0.5;
    }
    i = j;
  }
  for (size_t k = 0; k < ellipsoids.size(); ++k) (*area)[k] = std::max((*area)[k], view_area[k]);
}

}  // namespace

PbNbvStrategy::PbNbvStrategy(const config::PbNbvOptions& options) : options_(options) {}

Decision PbNbvStrategy::Plan(const PlanningInput& input) {
  const int image_px = std::max(1, options_.image_px());
  // The map: the grid's cells clustered into ellipsoids.
  const auto make_map = [&](const OccupancyGrid& grid) {
    return ClusterCells(grid, std::max(1, options_.cluster_cells()));
  };
  const auto score = [&](const OccupancyGrid&, const std::vector<Ellipsoid>& ellipsoids,
                         const std::vector<VirtualView>& views) {
    std::vector<double> area(ellipsoids.size(), 0.0);
    for (const VirtualView& view : views) {
      ScoreView(ellipsoids, view, image_px, options_.ellipse_sigma(), &area);
    }
    double total = 0;
    for (double x : area) total += x;
    return total;
  };
  return PlanOnGrid(input, options_.grid(), options_.views_per_segment(), &track_, make_map, score);
}

}  // namespace aurora::planner
