#include "common/wire/pose_wire.h"

namespace aurora::wire {

void ToLcm(const Eigen::Isometry3d& X_AB, int64_t utime, aurora::pose_t* msg) {
  msg->utime = utime;
  const Eigen::Vector3d p = X_AB.translation();
  Eigen::Quaterniond q(X_AB.rotation());
  if (q.w() < 0) q.coeffs() *= -1.0;  // one canonical sign
  for (int i = 0; i < 3; ++i) msg->p_AB_m[i] = p[i];
  msg->q_AB_wxyz[0] = q.w();
  msg->q_AB_wxyz[1] = q.x();
  msg->q_AB_wxyz[2] = q.y();
  msg->q_AB_wxyz[3] = q.z();
}

aurora::pose_t ToLcm(const Eigen::Isometry3d& X_AB, int64_t utime) {
  aurora::pose_t msg;
  ToLcm(X_AB, utime, &msg);
  return msg;
}

Eigen::Isometry3d FromLcm(const aurora::pose_t& msg) {
  Eigen::Quaterniond q(msg.q_AB_wxyz[0], msg.q_AB_wxyz[1], msg.q_AB_wxyz[2], msg.q_AB_wxyz[3]);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(msg.p_AB_m[0], msg.p_AB_m[1], msg.p_AB_m[2]);
  return X;
}

}  // namespace aurora::wire
