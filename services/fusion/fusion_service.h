#pragma once

#include "aurora/keyframe_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "common/bus/service_context.h"
#include "services/fusion/fusion.h"
#include "services/fusion/proto/fusion_options.pb.h"

namespace aurora::fusion {

// Wire conversions (pure functions). @throws image::ImageError for a bad depth image.
DepthKeyframe FromLcm(const aurora::keyframe_t& msg);
aurora::point_cloud_t ToLcm(const std::vector<FusedPoint>& cloud, int64_t utime, int64_t seq,
                            int32_t keyframes, int32_t last_keyframe_id);

// The fusion service: integrates each keyframe (AURORA_KEYFRAME) and publishes the fused
// cloud in the object frame on AURORA_FUSED_CLOUD, stamped with the keyframe's utime (the
// planner knows from it that fusion has caught up). Mesh extraction comes with the episodes.
class FusionService {
 public:
  FusionService(const config::FusionOptions& options, const bus::ServiceContext& context);

  const Fusion& fusion() const { return fusion_; }

 private:
  void OnKeyframe(const aurora::keyframe_t& keyframe);

  const config::FusionOptions options_;
  bus::ServiceContext context_;
  Fusion fusion_;
  int64_t seq_ = 0;
  int64_t& keyframes_received_;
  int64_t& keyframes_refused_;
  int64_t& cloud_points_;
  int64_t& last_integrate_us_;
};

}  // namespace aurora::fusion
