#pragma once

#include <cstddef>

#include "common/config/rig_calibration.h"
#include "services/camera/core/sim_renderer.h"
#include "services/fusion/core/fusion.h"

namespace aurora::testing {

// The depth keyframe of a rendered sim frame, as the tracker makes one with the true mask:
// the measured depth on the object's mask (0 off it), the frame's X_CO and `camera` (the
// rig's). With `scene_depth`, also the depth off the mask (0 on it: what the camera saw past
// the object, for the free-space volume). For tests and benches.
inline fusion::DepthKeyframe SimKeyframe(const camera::SimFrame& f,
                                         const config::CameraModel& camera,
                                         bool scene_depth = false) {
  fusion::DepthKeyframe kf;
  kf.X_CO = f.X_CO;
  kf.camera = camera;
  kf.width = f.depth.width;
  kf.height = f.depth.height;
  kf.depth_mm = f.depth.data;
  for (size_t i = 0; i < kf.depth_mm.size(); ++i) {
    if (!f.mask.data[i]) kf.depth_mm[i] = 0;
  }
  if (scene_depth) {
    kf.scene_depth_mm = f.depth.data;
    for (size_t i = 0; i < kf.scene_depth_mm.size(); ++i) {
      if (f.mask.data[i]) kf.scene_depth_mm[i] = 0;
    }
  }
  return kf;
}

}  // namespace aurora::testing
