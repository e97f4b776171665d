#pragma once

#include <string>

#include "services/planner/core/occupancy_grid.h"
#include "services/planner/core/predicted_views.h"
#include "services/planner/core/strategy.h"

namespace aurora::planner {

// Projection-based NBV (PB-NBV, Jia et al., RA-L 2025), adapted to a fixed camera and an
// object turned in the hand.
//
// Map: the OccupancyGrid of volumetric-ig (with its CameraTrack). Frontier cells: unknown
// cells 6-adjacent to a free cell (the boundary between explored space and what no camera
// has seen through).
// Clusters: frontier and occupied cells are clustered separately; each cluster is an
// ellipsoid (mean and covariance of its cells' centres, each cell a uniform cube).
// Adaptation 1: where PB-NBV fits a Gaussian mixture per class, the clusters here are the
// cells of each cluster_cells³ block of the grid (deterministic, no iterations).
// Candidates: for each action, the camera centres in O along its segment
// (PredictedCameraPoses_O), each with a virtual image aimed at the grid (VirtualView).
// Projection: every ellipsoid is projected into the image as an ellipse (its covariance
// through the projection's Jacobian at the mean) and rasterised at ellipse_sigma, with
// the depth of its mean.
// Score: per pixel, the ellipses that cover it in depth order; frontier ellipses in front of
// the first occupied one count, the k-th (from 0) with weight 0.5^k as PB-NBV's depth rank;
// an occupied ellipse hides everything behind it.
// Adaptation 2: PB-NBV scores frontier pixels minus occupied pixels of one view; here the
// score is the visible (weighted) frontier area alone, and a cluster seen from several views
// of a segment counts with its largest area among them (the segment observes the union, as
// in volumetric-ig). Units: pixels of the virtual image.
// The action with the largest score is chosen; without a cloud (the first step): +z, all
// scores 0. Diagnostics as volumetric-ig (gp_update_ms: grid and clusters).
// Options: config::PbNbvOptions (PlannerOptions.pb_nbv in a config).
class PbNbvStrategy : public Strategy {
 public:
  explicit PbNbvStrategy(const config::PbNbvOptions& options = {});
  const std::string& name() const override { return name_; }
  Decision Plan(const PlanningInput& input) override;

 private:
  const config::PbNbvOptions options_;
  CameraTrack track_;  // the cameras that saw the cloud this episode (space carving)
  std::string name_ = "pb-nbv";
};

}  // namespace aurora::planner
