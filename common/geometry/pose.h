#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "aurora/pose_t.hpp"
#include "common/proto/rig_calibration.pb.h"

namespace aurora::geometry {

// X_AB (B in A) from a config pose. The quaternion is normalised.
Eigen::Isometry3d FromConfig(const config::Pose& pose);

// Pure conversions to and from the wire type.
void ToLcm(const Eigen::Isometry3d& X_AB, int64_t utime, aurora::pose_t* msg);
aurora::pose_t ToLcm(const Eigen::Isometry3d& X_AB, int64_t utime);
Eigen::Isometry3d FromLcm(const aurora::pose_t& msg);

}  // namespace aurora::geometry
