#include "services/planner/core/occupancy_grid.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "common/geometry/angles.h"
#include "services/planner/core/predicted_views.h"

namespace aurora::planner {
namespace {

// Near-uniform unit directions (a Fibonacci lattice).
std::vector<Eigen::Vector3d> Directions(int count) {
  constexpr double kGolden = geometry::kPi * 2.7639320225002102;  // pi (3 - sqrt 5)
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / count;
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    out.emplace_back(rho * std::cos(kGolden * i), rho * std::sin(kGolden * i), z);
  }
  return out;
}

// Where the cameras that saw the cloud were (see OccupancyGrid): each line of sight meets
// the sphere of radius `distance_m` about O's origin at one centre; the centres are binned
// by direction and the fullest bins kept, each as its mean centre.
std::vector<Eigen::Vector3d> PastCameras_O(const std::vector<Eigen::Vector3f>& points_O,
                                           const std::vector<Eigen::Vector3f>& view_dirs_O,
                                           double distance_m,
                                           const config::OccupancyGridOptions& options) {
  const std::vector<Eigen::Vector3d> bins =
      Directions(std::max(1, options.carving_direction_bins()));
  std::vector<Eigen::Vector3d> sum(bins.size(), Eigen::Vector3d::Zero());
  std::vector<int> count(bins.size(), 0);
  for (size_t i = 0; i < points_O.size(); ++i) {
    const Eigen::Vector3d p = points_O[i].cast<double>(), d = view_dirs_O[i].cast<double>();
    // |p + t d| = distance_m, t > 0 (d unit).
    const double pd = p.dot(d), disc = pd * pd - p.squaredNorm() + distance_m * distance_m;
    if (!(disc > 0) || !(d.squaredNorm() > 0.5)) continue;
    const Eigen::Vector3d c = p + (-pd + std::sqrt(disc)) * d;
    size_t best = 0;
    for (size_t k = 1; k < bins.size(); ++k) {
      if (bins[k].dot(c) > bins[best].dot(c)) best = k;
    }
    sum[best] += c;
    ++count[best];
  }
  std::vector<size_t> order(bins.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return count[a] > count[b]; });
  const double min_count = std::max(1.0, options.min_carving_share() * points_O.size());
  std::vector<Eigen::Vector3d> out;
  for (size_t k : order) {
    if (static_cast<int>(out.size()) >= options.max_carving_views() || count[k] < min_count) break;
    out.push_back(distance_m * sum[k].normalized());
  }
  return out;
}

}  // namespace

OccupancyGrid::OccupancyGrid(const std::vector<Eigen::Vector3f>& points_O,
                             const std::vector<Eigen::Vector3f>& view_dirs_O,
                             const Eigen::Vector3d& camera_O,
                             const config::OccupancyGridOptions& options,
                             const std::vector<Eigen::Vector3d>& recorded_cameras_O)
    : n_(std::max(2, options.cells_per_side())) {
  assert(!points_O.empty());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const Eigen::Vector3f& p : points_O) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  const double side =
      std::max(options.min_side_m(), (1.0 + 2.0 * options.padding()) * (hi - lo).maxCoeff());
  h_ = side / n_;
  min_O_ = 0.5 * (lo + hi) - Eigen::Vector3d::Constant(0.5 * side);
  cells_.assign(static_cast<size_t>(n_) * n_ * n_, Cell::kUnknown);

  // Free space first (every cell a line of sight crosses, the point's own excepted), then
  // the points, so that occupied overrides free.
  const bool have_dirs = view_dirs_O.size() == points_O.size();
  for (size_t i = 0; i < points_O.size(); ++i) {
    const Eigen::Vector3d p = points_O[i].cast<double>();
    const Eigen::Vector3d d =
        have_dirs ? Eigen::Vector3d(view_dirs_O[i].cast<double>()) : Eigen::Vector3d(camera_O - p);
    if (!(d.squaredNorm() > 0)) continue;
    const int own = Index(CellOf(p).cwiseMax(0).cwiseMin(n_ - 1));
    Traverse(p, d, [&](int index) {
      if (index != own) cells_[static_cast<size_t>(index)] = Cell::kFree;
      return true;
    });
  }
  for (const Eigen::Vector3f& p : points_O) {
    const Eigen::Vector3i c = CellOf(p.cast<double>());
    if (Contains(c)) cells_[static_cast<size_t>(Index(c))] = Cell::kOccupied;
  }

  // Centres within a cell of one already kept would carve nothing new (the track holds the
  // camera now too).
  const auto add_camera = [&](const Eigen::Vector3d& c) {
    for (const Eigen::Vector3d& kept : carving_cameras_O_) {
      if ((kept - c).norm() < h_) return;
    }
    carving_cameras_O_.push_back(c);
  };
  add_camera(camera_O);
  if (have_dirs) {
    for (const Eigen::Vector3d& c :
         PastCameras_O(points_O, view_dirs_O, camera_O.norm(), options)) {
      add_camera(c);
    }
  }
  for (const Eigen::Vector3d& c : recorded_cameras_O) add_camera(c);
  std::vector<int> occupied, unknown;
  for (int index = 0; index < static_cast<int>(cells_.size()); ++index) {
    if (at(index) == Cell::kOccupied) occupied.push_back(index);
    if (at(index) == Cell::kUnknown) unknown.push_back(index);
  }
  for (const Eigen::Vector3d& c : carving_cameras_O_) CarveFrom(c, occupied, &unknown);
}

void OccupancyGrid::CarveFrom(const Eigen::Vector3d& camera_O, const std::vector<int>& occupied,
                              std::vector<int>* unknown) {
  const double half_diagonal_m = 0.5 * std::sqrt(3.0) * h_;
  const VirtualView view(camera_O, centre_O(), bounding_radius_m(), Eigen::Vector3d::UnitZ());
  // About one pixel per cell at the grid's distance.
  const double distance_m = (centre_O() - camera_O).norm();
  const double f_px = distance_m / h_;
  const int size_px = std::min(1024, 2 * static_cast<int>(std::ceil(f_px * view.tan_half_fov)) + 2);
  const double c_px = 0.5 * size_px;
  std::vector<float> z_buffer(static_cast<size_t>(size_px) * size_px,
                              std::numeric_limits<float>::infinity());
  const auto project = [&](int index, double* z, int* u, int* v) {
    const Eigen::Vector3i c(index % n_, (index / n_) % n_, index / (n_ * n_));
    const Eigen::Vector3d x = view.R_VO * (CellCentre_O(c) - camera_O);
    if (x.z() <= half_diagonal_m) return false;
    *z = x.z();
    *u = static_cast<int>(std::floor(c_px + f_px * x.x() / x.z()));
    *v = static_cast<int>(std::floor(c_px + f_px * x.y() / x.z()));
    return *u >= 0 && *u < size_px && *v >= 0 && *v < size_px;
  };
  // The occupied cells, each splatted over its footprint (a square of its half diagonal) at
  // the depth of its front: the silhouette grows rather than shrinks (conservative), while a
  // cell one in front of the surface is carved (a shell of unknown cells around the object
  // would otherwise stay, seen by every view).
  for (int index : occupied) {
    double depth = 0;
    int u = 0, v = 0;
    if (!project(index, &depth, &u, &v)) continue;
    const int r = static_cast<int>(std::ceil(half_diagonal_m * f_px / depth));
    const auto near = static_cast<float>(depth - 0.5 * h_);
    for (int pv = std::max(0, v - r); pv <= std::min(size_px - 1, v + r); ++pv) {
      for (int pu = std::max(0, u - r); pu <= std::min(size_px - 1, u + r); ++pu) {
        float& zb = z_buffer[static_cast<size_t>(pv * size_px + pu)];
        zb = std::min(zb, near);
      }
    }
  }
  // Unknown cells whose centre lies in front of the z-buffer become free and leave the list.
  size_t kept = 0;
  for (int index : *unknown) {
    double depth = 0;
    int u = 0, v = 0;
    if (project(index, &depth, &u, &v) && depth < z_buffer[static_cast<size_t>(v * size_px + u)]) {
      cells_[static_cast<size_t>(index)] = Cell::kFree;
    } else {
      (*unknown)[kept++] = index;
    }
  }
  unknown->resize(kept);
}

Eigen::Vector3i OccupancyGrid::CellOf(const Eigen::Vector3d& p_O) const {
  return ((p_O - min_O_) / h_).array().floor().cast<int>();
}

int OccupancyGrid::Count(Cell state) const {
  return static_cast<int>(std::count(cells_.begin(), cells_.end(), state));
}

}  // namespace aurora::planner
