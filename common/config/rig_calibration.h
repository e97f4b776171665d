#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "common/proto/rig_calibration.pb.h"

namespace aurora::config {

struct CameraModel {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
  std::vector<double> distortion;  // Brown-Conrady, empty = none
};

// The rig calibration after validation, in the types the algorithms use.
struct Rig {
  std::string camera_id;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  // camera in the hand frame W
  CameraModel camera;
  double depth_min_m = 0;
  double depth_max_m = 0;
};

// Checks what field rules cannot: a unit quaternion, the principal point inside the image,
// depth_min_m < depth_max_m, at most 8 distortion coefficients. `source` names the file.
// @throws ConfigError
Rig RigFromConfig(const RigCalibration& calibration, const std::string& source);

// Loads and validates a rig calibration file. @throws ConfigError
Rig LoadRig(const std::string& path);

}  // namespace aurora::config
