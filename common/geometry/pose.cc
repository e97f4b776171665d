#include "common/geometry/pose.h"

namespace aurora::geometry {

Eigen::Isometry3d FromConfig(const config::Pose& pose) {
  Eigen::Quaterniond q(pose.q().w(), pose.q().x(), pose.q().y(), pose.q().z());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.p_m().x(), pose.p_m().y(), pose.p_m().z());
  return X;
}

}  // namespace aurora::geometry
