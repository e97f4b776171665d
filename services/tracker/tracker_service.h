#pragma once

#include <array>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "aurora/episode_control_t.hpp"
#include "aurora/hand_state_t.hpp"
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
#include "services/tracker/core/segmentation.h"
#include "services/tracker/proto/tracker_options.pb.h"

namespace aurora::tracker {

// A keyframe from a frame: the pose, X_WC, the depth intrinsics and the depth with every
// pixel outside `mask` set to 0 (no mask: all of it), compressed as the frame's depth was.
// `depth`: the frame's depth, decoded.
aurora::keyframe_t MakeKeyframe(const aurora::rgbd_frame_t& frame, const image::Depth16& depth,
                                const image::Mask8* mask, const Eigen::Isometry3d& X_CO,
                                const Eigen::Isometry3d& X_WC, int32_t keyframe_id);

// Why a frame's images are unusable ("" when they are consistent).
std::string CheckFrame(const aurora::rgbd_frame_t& frame);

// The tracker service: one object pose per RGB-D frame on AURORA_OBJECT_POSE and, for the
// frames the keyframe rule keeps, a keyframe (pose + masked depth + intrinsics + X_WC) on
// AURORA_KEYFRAME, published before the pose (in lockstep the pose is the frame's ack).
// Pose sources: TRUE_POSE (the simulation's truth), TRUE_NOISE (truth with seeded smooth
// errors), FEATURE_TRACKER (the CAD-free tracker on colour, depth and the mask; its quality
// goes into every pose, its losses and relocalisations into the status); frames without a
// pose are reported LOST (with the reason), recovered ones RECOVERED. The mask is the frame's
// mask_true (TRUE_MASK) or the tracker's own segmentation of the depth with the hand removed at the
// joints of AURORA_HAND_STATE (SEGMENTATION: the state of the frame's lockstep tick, in real
// time the one nearest in time). Where the frame has a truth mask, every pose carries the
// IoU of the mask used against it, and the status its median and 5th percentile so far (in
// thousandths). Frame loss and reordering are counted.
// Every pose carries the number of keyframes made so far; the last keyframe_pool_size
// keyframes are kept and sent again when fusion asks (AURORA_KEYFRAME_REQUEST), so a keyframe
// lost on the bus, sent before fusion listened or before fusion restarted is not lost.
// With $AURORA_RUN_DIR set, every keyframe is also written there (tracker_keyframes/<id>.lcm)
// before it is published, and the keyframe rule's state after it (tracker_state.pbtxt, a
// TrackerCheckpoint; each written whole and renamed): a tracker killed and respawned takes
// them back at its first frame if that frame comes later in the same camera stream, so
// keyframe ids go on and fusion's requests for keyframes made before the kill are answered.
// An episode START (AURORA_EPISODE; once per episode_id) resets the keyframe rule, the pool,
// the segment-end mark, the pose source and the segmentation at the first frame at or after the
// START's utime: a new episode's keyframes start at id 0.
class TrackerService {
 public:
  TrackerService(const config::TrackerOptions& options, const bus::ServiceContext& context);

  ~TrackerService();

  const FrameSequenceMonitor& sequence() const { return sequence_; }

 private:
  void OnFrame(const aurora::rgbd_frame_t& frame);
  void OnKeyframeRequest(const aurora::keyframe_request_t& request);
  void OnHandState(const aurora::hand_state_t& state);
  void OnEpisode(const aurora::episode_control_t& control);
  // A new episode: no keyframes, an empty pool (on disk too), a fresh pose source.
  void ResetEpisode();
  // At the first frame: the checkpoint's episode goes on if `frame_seq` follows it.
  void MaybeRestore(int64_t frame_seq);
  // The keyframe rule's state after keyframe `kf` (written before it is published).
  void SaveKeyframe(const aurora::keyframe_t& kf);
  void SaveCheckpoint(int64_t last_frame_seq);
  std::string KeyframePath(int32_t id) const;
  void RemoveKeyframeFiles();
  // The object's mask for `frame` by the configured source (nullopt: none).
  // `depth`: the frame's, decoded (needed by SEGMENTATION only).
  // `hand`: the hand state that goes with the frame (HandStateFor).
  struct HandJoints;
  std::optional<image::Mask8> FrameMask(const aurora::rgbd_frame_t& frame, const HandJoints* hand,
                                        const image::Depth16& depth,
                                        const std::optional<image::Mask8>& mask_true);
  // The hand state that goes with `frame`: the one of its tick, else the nearest in time
  // (null: none heard yet).
  const HandJoints* HandStateFor(const aurora::rgbd_frame_t& frame) const;
  // The joints of `hand`, the hand state that goes with `frame` (null: the grasp pose,
  // counted as a frame without a hand state).
  sim::JointVector JointsFor(const aurora::rgbd_frame_t& frame, const HandJoints* hand);
  // Whether a tracked frame whose hand state is `hand` is the first after the hand finished a
  // segment (`hand` says segment_done for a command not yet marked).
  bool AtSegmentEnd(const HandJoints* hand) const;
  void ObserveIoU(double iou);
  // One line of options_.trace_file for `pose` (its figures and the last segmentation's).
  void Trace(const aurora::object_pose_t& pose);
  // IoU at quantile `p` of the frames so far, in thousandths (-1: none).
  int64_t IoUQuantilePermille(double p) const;

  struct HandJoints {
    int64_t utime = 0;
    int64_t tick = -1;
    int64_t command_seq = -1;
    bool segment_done = false;
    sim::JointVector q{};
  };

  const config::TrackerOptions options_;
  bus::ServiceContext context_;
  config::Rig rig_;
  std::unique_ptr<PoseSource> pose_source_;
  KeyframeFilter keyframe_filter_;
  FrameSequenceMonitor sequence_;
  std::map<int32_t, aurora::keyframe_t> pool_;  // by keyframe id: the last ones sent
  std::unique_ptr<sim::HandModel> hand_model_;  // SEGMENTATION only
  std::unique_ptr<Segmentation> segmentation_;  // SEGMENTATION only
  SegmentationStats segmentation_stats_;        // of the last frame segmented
  std::ofstream trace_;                         // options_.trace_file (closed: none)
  std::optional<Eigen::Isometry3d> X_OtrueO_;   // the trace's alignment (its first pose)
  int64_t segment_end_keyframed_seq_ = -1;      // the command whose segment end was marked
  std::deque<HandJoints> hand_states_;          // the latest, oldest first
  std::array<int64_t, 1001> iou_histogram_{};   // frames by IoU in thousandths
  int64_t restarts_seen_ = 0;
  // The last segmented frame's pixels removed as the hand's or flying (the view check's).
  image::Mask8 removed_;
  std::string state_path_;                               // "": no checkpoint (AURORA_RUN_DIR unset)
  std::string keyframe_dir_;                             // the pool on disk
  std::optional<config::TrackerCheckpoint> checkpoint_;  // read at start, until the first frame
  std::string episode_id_;                 // of the last START taken (repeats are ignored)
  std::optional<int64_t> reset_at_utime_;  // a START's: reset at the first frame from then
  int64_t& restored_;
  int64_t& keyframes_restored_;
  int64_t& episodes_started_;
  int64_t& keyframes_;
  int64_t& frames_received_;
  int64_t& frames_missing_;
  int64_t& frames_out_of_order_;
  int64_t& source_restarts_;
  int64_t& frames_invalid_;
  int64_t& keyframes_resent_;
  int64_t& keyframe_requests_unanswerable_;
  int64_t& mask_iou_frames_;
  int64_t& mask_iou_median_permille_;
  int64_t& mask_iou_p5_permille_;
  int64_t& frames_without_hand_state_;
  int64_t& hand_state_tick_mismatches_;
  // The CAD-free tracker (FEATURE_TRACKER): frames declared lost, relocalisations, keyframes
  // added to its own pool and joint pool optimisations.
  int64_t& frames_lost_;
  int64_t& relocalisations_;
  int64_t& tracker_pool_keyframes_;
  int64_t& tracker_pool_optimisations_;
  int64_t& relocalisations_refused_;  // by the view check
};

}  // namespace aurora::tracker
