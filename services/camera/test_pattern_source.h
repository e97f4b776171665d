#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "common/config/rig_calibration.h"

namespace aurora::camera {

// One registered RGB-D image with its truth, in plain buffers (no bus types).
struct RgbdImages {
  int width_px = 0;
  int height_px = 0;
  std::vector<uint8_t> rgb;         // width*height*3, R G B
  std::vector<uint16_t> depth_mm;   // width*height, 0 = invalid
  std::vector<uint8_t> mask;        // width*height, 255 = object
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
};

// A synthetic scene with exact truth, for bus and bandwidth checks: a textured disc (the
// "object") circling in front of a background plane. Frame `seq` is a pure function of seq.
class TestPatternSource {
 public:
  explicit TestPatternSource(const config::CameraModel& camera);

  RgbdImages Render(int64_t seq) const;

  static constexpr double kBackgroundDepthM = 0.80;
  static constexpr double kDiscDepthM = 0.60;
  static constexpr int kFramesPerTurn = 90;

 private:
  config::CameraModel camera_;
};

}  // namespace aurora::camera
