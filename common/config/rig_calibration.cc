#include "common/config/rig_calibration.h"

#include <cmath>

#include "common/config/config_loader.h"
#include "common/geometry/pose.h"

namespace aurora::config {

Rig RigFromConfig(const RigCalibration& c, const std::string& source) {
  const Quaternion& q = c.x_wc().q();
  const double norm = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  if (std::abs(norm - 1.0) > 1e-6) {
    throw ConfigError(source + ": field 'X_WC.q' is not a unit quaternion (norm " +
                      std::to_string(norm) + ", allowed 1 +- 1e-6)");
  }
  const CameraIntrinsics& k = c.intrinsics();
  if (k.cx_px() >= k.width_px() || k.cy_px() >= k.height_px()) {
    throw ConfigError(source + ": field 'intrinsics.cx_px/cy_px' lies outside the " +
                      std::to_string(k.width_px()) + "x" + std::to_string(k.height_px()) +
                      " image (allowed 0 <= cx < width, 0 <= cy < height)");
  }
  if (k.distortion_size() > 8) {
    throw ConfigError(source + ": field 'intrinsics.distortion' has " +
                      std::to_string(k.distortion_size()) + " coefficients (allowed at most 8)");
  }
  if (!(c.depth_min_m() < c.depth_max_m())) {
    throw ConfigError(source + ": field 'depth_min_m' must be below 'depth_max_m'");
  }
  Rig rig;
  rig.camera_id = c.camera_id();
  rig.X_WC = geometry::FromConfig(c.x_wc());
  rig.camera.width_px = k.width_px();
  rig.camera.height_px = k.height_px();
  rig.camera.fx_px = k.fx_px();
  rig.camera.fy_px = k.fy_px();
  rig.camera.cx_px = k.cx_px();
  rig.camera.cy_px = k.cy_px();
  rig.camera.distortion.assign(k.distortion().begin(), k.distortion().end());
  rig.depth_min_m = c.depth_min_m();
  rig.depth_max_m = c.depth_max_m();
  return rig;
}

Rig LoadRig(const std::string& path) {
  RigCalibration calibration;
  LoadConfigFile(path, &calibration);
  return RigFromConfig(calibration, path);
}

}  // namespace aurora::config
