#pragma once

#include <map>
#include <string>

#include "aurora/keyframe_request_t.hpp"
#include "aurora/keyframe_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "aurora/rgbd_frame_t.hpp"
#include "common/bus/service_context.h"
#include "common/config/rig_calibration.h"
#include "common/image/image.h"
#include "services/tracker/core/frame_sequence_monitor.h"
#include "services/tracker/core/keyframe_filter.h"
#include "services/tracker/core/pose_source.h"
#include "services/tracker/proto/tracker_options.pb.h"

namespace aurora::tracker {

// A keyframe from a frame: the pose, X_WC, the depth intrinsics and the depth with every
// pixel outside `mask` set to 0 (no mask: all of it), compressed as the frame's depth was.
aurora::keyframe_t MakeKeyframe(const aurora::rgbd_frame_t& frame, const image::Mask8* mask,
                                const Eigen::Isometry3d& X_CO, const Eigen::Isometry3d& X_WC,
                                int32_t keyframe_id);

// Why a frame's images are unusable ("" when they are consistent).
std::string CheckFrame(const aurora::rgbd_frame_t& frame);

// The tracker service: one object pose per RGB-D frame on AURORA_OBJECT_POSE and, for the
// frames the keyframe rule keeps, a keyframe (pose + masked depth + intrinsics + X_WC) on
// AURORA_KEYFRAME, published before the pose (in lockstep the pose is the frame's ack).
// Pose sources: TRUE_POSE (the simulation's truth), TRUE_NOISE (truth with seeded smooth
// errors); frames without a pose are reported LOST. The mask is the frame's mask_true until
// segmentation lands with the CAD-free tracker. Frame loss and reordering are counted.
// Every pose carries the number of keyframes made so far; the last keyframe_pool_size
// keyframes are kept and sent again when fusion asks (AURORA_KEYFRAME_REQUEST), so a keyframe
// lost on the bus, sent before fusion listened or before fusion restarted is not lost.
class TrackerService {
 public:
  TrackerService(const config::TrackerOptions& options, const bus::ServiceContext& context);

  const FrameSequenceMonitor& sequence() const { return sequence_; }

 private:
  void OnFrame(const aurora::rgbd_frame_t& frame);
  void OnKeyframeRequest(const aurora::keyframe_request_t& request);

  const config::TrackerOptions options_;
  bus::ServiceContext context_;
  config::Rig rig_;
  std::unique_ptr<PoseSource> pose_source_;
  KeyframeFilter keyframe_filter_;
  FrameSequenceMonitor sequence_;
  std::map<int32_t, aurora::keyframe_t> pool_;  // by keyframe id: the last ones sent
  int64_t& keyframes_;
  int64_t& frames_received_;
  int64_t& frames_missing_;
  int64_t& frames_out_of_order_;
  int64_t& source_restarts_;
  int64_t& frames_invalid_;
  int64_t& keyframes_resent_;
  int64_t& keyframe_requests_unanswerable_;
};

}  // namespace aurora::tracker
