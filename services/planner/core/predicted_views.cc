#include "services/planner/core/predicted_views.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "common/geometry/angles.h"

namespace aurora::planner {

std::vector<Eigen::Isometry3d> PredictedCameraPoses_O(const PlanningInput& input, sim::Axis axis,
                                                      int num_views) {
  assert(num_views >= 1);
  const Eigen::Vector3d a_W = sim::AxisDirection_W(axis);
  std::vector<Eigen::Isometry3d> X_OC;
  X_OC.reserve(static_cast<size_t>(num_views));
  for (int k = 1; k <= num_views; ++k) {
    const double theta = input.segment_rotation_rad * k / num_views;
    Eigen::Isometry3d X_WO = input.X_WO;
    X_WO.linear() = Eigen::AngleAxisd(theta, a_W).toRotationMatrix() * input.X_WO.linear();
    X_OC.push_back(X_WO.inverse() * input.X_WC);
  }
  return X_OC;
}

VirtualView::VirtualView(const Eigen::Vector3d& c, const Eigen::Vector3d& centre_O, double radius_m,
                         const Eigen::Vector3d& down_O)
    : c_O(c) {
  constexpr double kMaxHalfFov_rad = geometry::DegToRad(80.0);
  const Eigen::Vector3d to_centre = centre_O - c_O;
  const double distance_m = to_centre.norm();
  const Eigen::Vector3d forward =
      distance_m > 0 ? Eigen::Vector3d(to_centre / distance_m) : Eigen::Vector3d::UnitZ();
  Eigen::Vector3d right = down_O.cross(forward);
  if (right.norm() < 1e-9) right = forward.unitOrthogonal();
  right.normalize();
  const Eigen::Vector3d down = forward.cross(right);
  R_VO.row(0) = right.transpose();
  R_VO.row(1) = down.transpose();
  R_VO.row(2) = forward.transpose();
  const double half_fov =
      radius_m < distance_m ? std::asin(radius_m / distance_m) : kMaxHalfFov_rad;
  tan_half_fov = std::tan(std::min(half_fov, kMaxHalfFov_rad));
}

Eigen::Vector3d VirtualView::Ray_O(double u, double v) const {
  return R_VO.transpose() * Eigen::Vector3d(u * tan_half_fov, v * tan_half_fov, 1.0).normalized();
}

CameraTrack::CameraTrack(int views_per_segment)
    : views_per_segment_(std::max(1, views_per_segment)) {}

void CameraTrack::Observe(const PlanningInput& input) {
  if (input.step == 0) {
    centres_O_.clear();
    pending_ = false;
  }
  if (pending_) {
    const std::vector<Eigen::Isometry3d> sweep =
        PredictedCameraPoses_O(pending_input_, pending_action_, views_per_segment_);
    // The end is the camera now, known exactly: recorded below.
    for (size_t k = 0; k + 1 < sweep.size(); ++k) centres_O_.push_back(sweep[k].translation());
    pending_ = false;
  }
  centres_O_.push_back(CurrentCamera_O(input).translation());
}

void CameraTrack::Chose(const PlanningInput& input, sim::Axis action) {
  pending_ = action != sim::Axis::kStop;
  pending_input_.X_WO = input.X_WO;
  pending_input_.X_WC = input.X_WC;
  pending_input_.segment_rotation_rad = input.segment_rotation_rad;
  pending_action_ = action;
}

Eigen::Isometry3d CurrentCamera_O(const PlanningInput& input) {
  return input.X_WO.inverse() * input.X_WC;
}

}  // namespace aurora::planner
