#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "services/tracker/proto/tracker_options.pb.h"

namespace aurora::tracker {

// What the filter measured for one frame.
struct KeyframeDecision {
  bool is_keyframe = false;
  double visible_area_fraction = 0;  // A_t: mask area over the largest area seen so far
  double delta_theta_rad = 0;        // rotation since the last keyframe (Eq. app_relative_motion)
  double delta_p_m = 0;              // translation since the last keyframe
  double pose_update = 0;            // e(t) = ||log(dT)||, dT since the previous frame
};

// The paper's keyframe rule (appendix, Eq. app_keyframe_rule):
//   t in K  <=>  A_t >= tau_A  and  e(t) <= tau_E  and  max(dtheta/tau_R, dp/tau_T) >= 1,
// with dT = X_CO(t-)^-1 X_CO(t) against the last keyframe t-. Two readings of the paper:
// A_t is relative to the largest mask area seen so far (the paper gives a fraction without
// its reference), and e(t) is the frame-to-frame update (against t- it could never pass
// tau_E = 0.03 once dtheta reaches tau_R = 10 deg). The first frame with enough area is a
// keyframe.
class KeyframeFilter {
 public:
  explicit KeyframeFilter(const config::KeyframeFilterOptions& options);

  KeyframeDecision Observe(const Eigen::Isometry3d& X_CO, int visible_area_px);

  int keyframes() const { return keyframes_; }

 private:
  const config::KeyframeFilterOptions options_;
  std::optional<Eigen::Isometry3d> last_keyframe_;
  std::optional<Eigen::Isometry3d> previous_;
  int max_area_px_ = 0;
  int keyframes_ = 0;
};

// ||log(T)|| for T in SE(3): the norm of the twist (rho, phi), rho = V^-1 t.
double Se3LogNorm(const Eigen::Isometry3d& T);

}  // namespace aurora::tracker
