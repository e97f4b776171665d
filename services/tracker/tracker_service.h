#pragma once

#include <string>

#include "aurora/object_pose_t.hpp"
#include "aurora/rgbd_frame_t.hpp"
#include "common/bus/service_context.h"
#include "services/tracker/frame_sequence_monitor.h"
#include "services/tracker/proto/tracker_options.pb.h"

namespace aurora::tracker {

// Why a frame's images are unusable ("" when they are consistent).
std::string CheckFrame(const aurora::rgbd_frame_t& frame);

// The tracker service: one object pose per RGB-D frame on AURORA_OBJECT_POSE.
// Pose source TRUE_POSE passes the simulation truth through (frames without truth are
// reported LOST). Frame loss and reordering are counted in the heartbeat.
class TrackerService {
 public:
  TrackerService(const config::TrackerOptions& options, const bus::ServiceContext& context);

  const FrameSequenceMonitor& sequence() const { return sequence_; }

 private:
  void OnFrame(const aurora::rgbd_frame_t& frame);

  const config::TrackerOptions options_;
  bus::ServiceContext context_;
  FrameSequenceMonitor sequence_;
  int64_t& frames_received_;
  int64_t& frames_missing_;
  int64_t& frames_out_of_order_;
  int64_t& source_restarts_;
  int64_t& frames_invalid_;
};

}  // namespace aurora::tracker
