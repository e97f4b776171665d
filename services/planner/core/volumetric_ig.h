#pragma once

#include <string>

#include "services/planner/core/occupancy_grid.h"
#include "services/planner/core/predicted_views.h"
#include "services/planner/core/strategy.h"

namespace aurora::planner {

// Volumetric information gain on an occupancy grid (Isler et al. ICRA 2016; Delmerico et
// al. AURO 2018), adapted to a fixed camera and an object turned in the hand.
//
// Map: OccupancyGrid over P_t in O, rebuilt at every step (occupied where points fall; free
// along each point's line of sight and where the cameras looked past the object: the cameras
// this strategy recorded over the episode, CameraTrack, and those recovered from the view
// directions; unknown elsewhere). The cloud holds no misses, so free space is inferred.
// Candidates: for each action, the camera centre in O while the segment runs
// (PredictedCameraPoses_O: the object turns about the W axis, so in O the camera orbits by
// the inverse rotation).
// Gain: from each predicted centre, rays_per_side² rays over the grid (VirtualView); along
// each ray the entropy (CellEntropyBits: 1 bit per unknown cell) of the cells met before
// the first occupied one. A cell counts once per action however many of its views or rays
// meet it (the union of what the segment observes), so the score is the number of unknown
// cells the action would observe, in bits. The action with the largest gain is chosen; the
// scores are the gains. Without a cloud (the first step): +z, all scores 0.
// Diagnostics: gp_update_ms holds the map build, scoring_ms the three actions' ray casting,
// nbv_dir_O the direction from the grid's centre to the chosen action's last view.
// The hand is not modelled: what fingers hid is carved as free (OccupancyGrid).
// Options: config::VolumetricIgOptions (PlannerOptions.volumetric_ig in a config).
class VolumetricIgStrategy : public Strategy {
 public:
  explicit VolumetricIgStrategy(const config::VolumetricIgOptions& options = {});
  const std::string& name() const override { return name_; }
  Decision Plan(const PlanningInput& input) override;

 private:
  const config::VolumetricIgOptions options_;
  CameraTrack track_;  // the cameras that saw the cloud this episode (space carving)
  std::string name_ = "volumetric-ig";
};

}  // namespace aurora::planner
