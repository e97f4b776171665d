#pragma once

#include <Eigen/Geometry>
#include <cstdint>

#include "common/proto/rig_calibration.pb.h"

namespace aurora::geometry {

// X_AB (B in A) from a config pose. The quaternion is normalised.
Eigen::Isometry3d FromConfig(const config::Pose& pose);

}  // namespace aurora::geometry
