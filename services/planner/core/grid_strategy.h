#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <vector>

#include "common/clock/clock.h"
#include "services/planner/core/occupancy_grid.h"
#include "services/planner/core/predicted_views.h"
#include "services/planner/core/strategy.h"

namespace aurora::planner {

// The step every strategy that scores actions on an OccupancyGrid takes (volumetric-ig,
// pb-nbv), around its own map and score: the first step (no cloud) is +z with all scores 0;
// otherwise the grid over P_t and `make_map(grid)`, what the strategy derives from it (both
// timed as gp_update_ms); then each action's score `score(grid, map, views)`, over the
// VirtualViews from its predicted camera centres in O (timed as scoring_ms). The action with
// the largest score is chosen; nbv_dir_O is the direction from the grid's centre to the
// chosen action's last view, nbv_dir_W the same direction in W now. `track` is the
// strategy's CameraTrack (it sees the step and the choice; its centres carve the grid).
template <typename MakeMap, typename Score>
Decision PlanOnGrid(const PlanningInput& input, const config::OccupancyGridOptions& grid_options,
                    int views_per_segment, CameraTrack* track, MakeMap make_map, Score score) {
  Decision d;
  track->Observe(input);
  if (input.points_O.empty()) {  // +z, scores 0
    track->Chose(input, d.action);
    return d;
  }
  const double t0 = clock::MonotonicSeconds();
  const OccupancyGrid grid(input.points_O, input.view_dirs_O, CurrentCamera_O(input).translation(),
                           grid_options, track->centres_O());
  auto map = make_map(grid);
  const double t_map = clock::MonotonicSeconds();
  d.gp_update_ms = static_cast<float>(1e3 * (t_map - t0));

  std::vector<Eigen::Vector3d> nbv_dirs_O(kActions.size(), Eigen::Vector3d::Zero());
  for (size_t a = 0; a < kActions.size(); ++a) {
    const std::vector<Eigen::Isometry3d> poses =
        PredictedCameraPoses_O(input, kActions[a], std::max(1, views_per_segment));
    std::vector<VirtualView> views;
    views.reserve(poses.size());
    for (const Eigen::Isometry3d& X_OC : poses) {
      views.emplace_back(X_OC.translation(), grid.centre_O(), grid.bounding_radius_m(),
                         X_OC.linear().col(1));
    }
    d.scores[a] = static_cast<float>(score(grid, map, views));
    nbv_dirs_O[a] = (poses.back().translation() - grid.centre_O()).normalized();
  }
  const auto best =
      static_cast<size_t>(std::max_element(d.scores.begin(), d.scores.end()) - d.scores.begin());
  d.action = kActions[best];
  track->Chose(input, d.action);
  d.nbv_dir_O = nbv_dirs_O[best];
  d.nbv_dir_W = input.X_WO.linear() * d.nbv_dir_O;
  d.scoring_ms = static_cast<float>(1e3 * (clock::MonotonicSeconds() - t_map));
  return d;
}

}  // namespace aurora::planner
