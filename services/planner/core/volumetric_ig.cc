#include "services/planner/core/volumetric_ig.h"

#include <algorithm>
#include <vector>

#include "common/clock/clock.h"
#include "services/planner/core/predicted_views.h"

namespace aurora::planner {

VolumetricIgStrategy::VolumetricIgStrategy(const config::VolumetricIgOptions& options)
    : options_(options) {}

Decision VolumetricIgStrategy::Plan(const PlanningInput& input) {
  Decision d;
  track_.Observe(input);
  if (input.points_O.empty()) {  // +z, scores 0
    track_.Chose(input, d.action);
    return d;
  }
  const double t0 = clock::MonotonicSeconds();
  const OccupancyGrid grid(input.points_O, input.view_dirs_O, CurrentCamera_O(input).translation(),
                           options_.grid(), track_.centres_O());
  const double t_grid = clock::MonotonicSeconds();
  d.gp_update_ms = static_cast<float>(1e3 * (t_grid - t0));  // the map update (the grid, here)

  const int m = std::max(1, options_.rays_per_side());
  const auto rear_weight = static_cast<float>(options_.rear_side_weight());
  // Per cell, the weight already credited to the action being scored: a cell counts once.
  std::vector<float> credited(static_cast<size_t>(grid.n()) * grid.n() * grid.n());
  std::vector<Eigen::Vector3d> nbv_dirs_O(kActions.size(), Eigen::Vector3d::Zero());
  for (size_t a = 0; a < kActions.size(); ++a) {
    std::fill(credited.begin(), credited.end(), 0.0f);
    double gain_bits = 0;
    const std::vector<Eigen::Isometry3d> views =
        PredictedCameraPoses_O(input, kActions[a], std::max(1, options_.views_per_segment()));
    for (const Eigen::Isometry3d& X_OC : views) {
      const VirtualView view(X_OC.translation(), grid.centre_O(), grid.bounding_radius_m(),
                             X_OC.linear().col(1));
      for (int i = 0; i < m; ++i) {
        for (int j = 0; j < m; ++j) {
          const double u = 2.0 * (j + 0.5) / m - 1.0, v = 2.0 * (i + 0.5) / m - 1.0;
          float weight = 1.0f;  // 1 in front of the first occupied cell, rear_weight behind
          grid.Traverse(view.c_O, view.Ray_O(u, v), [&](int index) {
            const OccupancyGrid::Cell cell = grid.at(index);
            if (cell == OccupancyGrid::Cell::kOccupied) {
              weight = rear_weight;
              return rear_weight > 0;
            }
            const auto w = static_cast<float>(weight * CellEntropyBits(cell));
            float& c = credited[static_cast<size_t>(index)];
            if (w > c) {
              gain_bits += w - c;
              c = w;
            }
            return true;
          });
        }
      }
    }
    d.scores[a] = static_cast<float>(gain_bits);
    nbv_dirs_O[a] = (views.back().translation() - grid.centre_O()).normalized();
  }
  const auto best =
      static_cast<size_t>(std::max_element(d.scores.begin(), d.scores.end()) - d.scores.begin());
  d.action = kActions[best];
  track_.Chose(input, d.action);
  // The view direction the chosen action ends at, from the object's centre (O), and the
  // direction that is in the hand frame now (the side that will face the camera).
  d.nbv_dir_O = nbv_dirs_O[best];
  d.nbv_dir_W = input.X_WO.linear() * d.nbv_dir_O;
  d.num_directions = m * m;
  d.scoring_ms = static_cast<float>(1e3 * (clock::MonotonicSeconds() - t_grid));
  return d;
}

}  // namespace aurora::planner
