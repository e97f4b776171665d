#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "common/sim/hand_model.h"
#include "services/planner/core/strategy.h"

namespace aurora::planner {

// Where the camera will be, seen from the object, while an action runs.
//
// An action turns the object about the fixed W axis a through its centre (the origin of O):
// R_WO(θ) = R(a, θ) R_WO, the camera fixed in W. In O the camera therefore moves by the
// inverse rotation: X_OC(θ) = X_OW(θ) X_WC with X_OW(θ) = [R(a, θ) R_WO, p_WO]^-1, i.e. the
// camera orbits the object about a_O = R_OW a by -θ.
//
// Returns X_OC after the fractions k / num_views of the segment, k = 1..num_views (the last
// is the view at the segment's end). @pre num_views >= 1
std::vector<Eigen::Isometry3d> PredictedCameraPoses_O(const PlanningInput& input, sim::Axis axis,
                                                      int num_views);

// A pinhole view from a predicted camera centre, aimed at a sphere that holds the object (the
// occupancy grid's): the real camera keeps the object in view, so only the part of its
// image that falls on the grid matters, and a virtual image over that part puts every ray
// or pixel where the object can be.
struct VirtualView {
  // Aims from `c_O` at the sphere (`centre_O`, `radius_m`); `down_O` orients the image (the
  // camera's y axis). The half field of view is capped at 80 degrees.
  VirtualView(const Eigen::Vector3d& c_O, const Eigen::Vector3d& centre_O, double radius_m,
              const Eigen::Vector3d& down_O);

  // Unit ray through the normalised image point (u, v) in [-1, 1]².
  Eigen::Vector3d Ray_O(double u, double v) const;

  Eigen::Vector3d c_O = Eigen::Vector3d::Zero();       // centre of projection
  Eigen::Matrix3d R_VO = Eigen::Matrix3d::Identity();  // rows: image right, down, forward
  double tan_half_fov = 1;
};

// The camera centres in O over an episode, as a strategy sees them at its planning steps: the
// camera at each step (exact: X_WO is known then) and the views predicted along each segment
// executed between two steps (the commanded axis at the nominal rate: slip and wobble make
// them approximate). These are the cameras that saw the cloud, for space carving.
class CameraTrack {
 public:
  // `views_per_segment`: centres recorded along a segment, its end (the next step's camera)
  // included.
  explicit CameraTrack(int views_per_segment = 6);

  // At a planning step, before planning: step 0 starts afresh; otherwise the segment chosen
  // at the previous step is recorded, then the camera now.
  void Observe(const PlanningInput& input);
  // The action chosen at this step (its segment is recorded at the next Observe).
  void Chose(const PlanningInput& input, sim::Axis action);

  const std::vector<Eigen::Vector3d>& centres_O() const { return centres_O_; }

 private:
  int views_per_segment_;
  std::vector<Eigen::Vector3d> centres_O_;
  bool pending_ = false;
  PlanningInput pending_input_;  // X_WO, X_WC and the rotation at the pending segment's start
  sim::Axis pending_action_ = sim::Axis::kStop;
};

// The camera now, in O.
Eigen::Isometry3d CurrentCamera_O(const PlanningInput& input);

}  // namespace aurora::planner
