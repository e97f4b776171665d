#include "services/planner/core/volumetric_ig.h"

#include <algorithm>
#include <vector>

#include "services/planner/core/grid_strategy.h"

namespace aurora::planner {

VolumetricIgStrategy::VolumetricIgStrategy(const config::VolumetricIgOptions& options)
    : options_(options) {}

Decision VolumetricIgStrategy::Plan(const PlanningInput& input) {
  const int m = std::max(1, options_.rays_per_side());
  const auto rear_weight = static_cast<float>(options_.rear_side_weight());
  // The map is the grid itself; per cell, the weight already credited to the action being
  // scored (a cell counts once).
  const auto make_map = [](const OccupancyGrid& grid) {
    return std::vector<float>(static_cast<size_t>(grid.n()) * grid.n() * grid.n());
  };
  const auto score = [&](const OccupancyGrid& grid, std::vector<float>& credited,
                         const std::vector<VirtualView>& views) {
    std::fill(credited.begin(), credited.end(), 0.0f);
    double gain_bits = 0;
    for (const VirtualView& view : views) {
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
    return gain_bits;
  };
  Decision d =
      PlanOnGrid(input, options_.grid(), options_.views_per_segment(), &track_, make_map, score);
  if (!input.points_O.empty()) d.num_directions = m * m;
  return d;
}

}  // namespace aurora::planner
