#pragma once

#include <cstdint>
#include <memory>

#include "aurora/rgbd_frame_t.hpp"
#include "common/bus/service_context.h"
#include "common/config/rig_calibration.h"
#include "services/camera/proto/camera_options.pb.h"
#include "services/camera/test_pattern_source.h"

namespace aurora::camera {

// Wire conversions (pure functions).
void ToLcm(const config::CameraModel& camera, int64_t utime, aurora::camera_intrinsics_t* msg);
aurora::rgbd_frame_t ToLcm(const RgbdImages& images, const config::Rig& rig, int64_t utime,
                           int64_t seq);

// The camera service: publishes RGB-D frames on AURORA_RGBD at frame_rate_hz from its source.
class CameraService {
 public:
  // @throws config::ConfigError for a bad rig calibration file.
  CameraService(const config::CameraOptions& options, const bus::ServiceContext& context);
  ~CameraService();

  int64_t frames_published() const { return next_seq_; }

 private:
  void PublishFrame();

  const config::CameraOptions options_;
  bus::ServiceContext context_;
  config::Rig rig_;
  std::unique_ptr<TestPatternSource> source_;
  bus::EventLoop::TimerId timer_ = 0;
  int64_t next_seq_ = 0;
  int64_t& frames_counter_;
};

}  // namespace aurora::camera
