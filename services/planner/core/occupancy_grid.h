#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "services/planner/proto/planner_options.pb.h"

namespace aurora::planner {

// A ternary occupancy grid in the object frame O, built from the fused cloud: a cell is
// occupied where a point of P_t falls, free where the cameras that saw the cloud looked
// through it, unknown elsewhere. Occupied wins over free (a grazing line of sight does not
// clear a neighbour's surface).
//
// Free space comes from two passes:
// 1. lines of sight: from each point along its view direction to the grid's edge;
// 2. space carving: the cloud holds hits only, but the camera also saw past the object (the
//    background) wherever the object was not; without that, cells beside the object that
//    every camera saw through would stay unknown and swamp every view's gain. The camera
//    centres are recovered from the view directions: the object turns about O's origin with
//    the camera fixed in W, so every past centre lies at the current camera's distance from
//    the origin, where a point's line of sight meets that sphere. The centres are binned by
//    direction; from each kept centre, the camera now and the centres a strategy recorded
//    over the episode (CameraTrack), a cell in front of every occupied cell along its pixel
//    (a z-buffer of the occupied cells) is free.
// Limits: a view direction is the mean over a point's observations, so a recovered centre
// can lie between the true ones; and a finger that hid the object from a camera is not in
// the cloud, so what it hid is carved as free (the hand-occlusion case Ray-GPIS handles).
class OccupancyGrid {
 public:
  enum class Cell : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

  // Lines of sight run from each point along its view_dirs_O entry (unit, towards the camera)
  // to the grid's edge; where `view_dirs_O` is empty (or its size differs from the cloud's)
  // they run towards `camera_O`, the camera now. `recorded_cameras_O`: camera centres known
  // to have seen the cloud (CameraTrack), which carve beside the recovered ones.
  // @pre !points_O.empty()
  OccupancyGrid(const std::vector<Eigen::Vector3f>& points_O,
                const std::vector<Eigen::Vector3f>& view_dirs_O, const Eigen::Vector3d& camera_O,
                const config::OccupancyGridOptions& options,
                const std::vector<Eigen::Vector3d>& recorded_cameras_O = {});

  int n() const { return n_; }
  double cell_size_m() const { return h_; }
  Eigen::Vector3d centre_O() const { return min_O_ + Eigen::Vector3d::Constant(0.5 * n_ * h_); }
  // Radius of the sphere through the grid's corners.
  double bounding_radius_m() const { return 0.5 * std::sqrt(3.0) * n_ * h_; }

  bool Contains(const Eigen::Vector3i& c) const {
    return (c.array() >= 0).all() && (c.array() < n_).all();
  }
  int Index(const Eigen::Vector3i& c) const { return (c.z() * n_ + c.y()) * n_ + c.x(); }
  Eigen::Vector3i CellOf(const Eigen::Vector3d& p_O) const;
  Eigen::Vector3d CellCentre_O(const Eigen::Vector3i& c) const {
    return min_O_ + h_ * (c.cast<double>() + Eigen::Vector3d::Constant(0.5));
  }
  Cell at(const Eigen::Vector3i& c) const { return cells_[static_cast<size_t>(Index(c))]; }
  Cell at(int index) const { return cells_[static_cast<size_t>(index)]; }
  int Count(Cell state) const;
  // The centres that carved (pass 2): the camera now, the recovered ones, the recorded ones.
  const std::vector<Eigen::Vector3d>& carving_cameras_O() const { return carving_cameras_O_; }

  // Visits, in order, the linear index of every cell the ray p_O + t d_O (t >= 0) crosses
  // inside the grid (Amanatides & Woo's traversal); stops where `visit` returns false.
  // `d_O` need not be unit.
  template <typename Visit>
  void Traverse(const Eigen::Vector3d& p_O, const Eigen::Vector3d& d_O, Visit visit) const;

 private:
  int n_ = 0;
  double h_ = 0;  // cell edge, m
  Eigen::Vector3d min_O_ = Eigen::Vector3d::Zero();
  std::vector<Cell> cells_;
  std::vector<Eigen::Vector3d> carving_cameras_O_;

  // Frees the `unknown` cells in front of the `occupied` ones seen from `camera_O` and drops
  // them from `unknown`.
  void CarveFrom(const Eigen::Vector3d& camera_O, const std::vector<int>& occupied,
                 std::vector<int>* unknown);
};

template <typename Visit>
void OccupancyGrid::Traverse(const Eigen::Vector3d& p_O, const Eigen::Vector3d& d_O,
                             Visit visit) const {
  // Clip to the grid's box (slabs).
  const double side = n_ * h_;
  double t_enter = 0, t_exit = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d_O[k] == 0) {
      if (p_O[k] < min_O_[k] || p_O[k] >= min_O_[k] + side) return;
      continue;
    }
    double t0 = (min_O_[k] - p_O[k]) / d_O[k], t1 = (min_O_[k] + side - p_O[k]) / d_O[k];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  if (!(t_enter < t_exit)) return;
  const Eigen::Vector3d start = p_O + t_enter * d_O;
  Eigen::Vector3i c = CellOf(start).cwiseMax(0).cwiseMin(n_ - 1);
  Eigen::Vector3i step;
  Eigen::Vector3d t_max, t_delta;
  for (int k = 0; k < 3; ++k) {
    if (d_O[k] > 0) {
      step[k] = 1;
      t_max[k] = (min_O_[k] + (c[k] + 1) * h_ - p_O[k]) / d_O[k];
      t_delta[k] = h_ / d_O[k];
    } else if (d_O[k] < 0) {
      step[k] = -1;
      t_max[k] = (min_O_[k] + c[k] * h_ - p_O[k]) / d_O[k];
      t_delta[k] = -h_ / d_O[k];
    } else {
      step[k] = 0;
      t_max[k] = t_delta[k] = std::numeric_limits<double>::infinity();
    }
  }
  while (true) {
    if (!visit(Index(c))) return;
    int k = 0;
    if (t_max[1] < t_max[k]) k = 1;
    if (t_max[2] < t_max[k]) k = 2;
    if (t_max[k] > t_exit) return;
    c[k] += step[k];
    if (c[k] < 0 || c[k] >= n_) return;
    t_max[k] += t_delta[k];
  }
}

// Binary entropy in bits of a cell's occupancy: unknown cells (p = 0.5) carry 1 bit, cells
// observed free or occupied none (the grid is ternary).
inline double CellEntropyBits(OccupancyGrid::Cell cell) {
  return cell == OccupancyGrid::Cell::kUnknown ? 1.0 : 0.0;
}

}  // namespace aurora::planner
