#pragma once

#include <Eigen/Geometry>
#include <cstdint>

#include "aurora/pose_t.hpp"
#include "common/wire/wire_only.h"

namespace aurora::wire {

// Pure conversions between a pose X_AB and the wire type (one canonical quaternion sign).
void ToLcm(const Eigen::Isometry3d& X_AB, int64_t utime, aurora::pose_t* msg);
aurora::pose_t ToLcm(const Eigen::Isometry3d& X_AB, int64_t utime);
Eigen::Isometry3d FromLcm(const aurora::pose_t& msg);

}  // namespace aurora::wire
