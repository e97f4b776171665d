#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/config/rig_calibration.h"
#include "common/image/image.h"
#include "services/tracker/proto/tracker_options.pb.h"

namespace aurora::tracker {

// One RGB-D frame as the tracker sees it. Colour and depth are registered (the same pinhole
// model, as the sim camera and the dataset source deliver them); distortion is ignored.
struct TrackerInput {
  const image::Rgb8* color = nullptr;
  const image::Depth16* depth = nullptr;  // millimetres, 0 = invalid
  const image::Mask8* mask = nullptr;     // the object (nonzero); null = no mask (lost)
  // Pixels the segmentation removed as the hand's (nonzero; null: none known): the view check
  // (view_neutral_removed) judges no point that lands there.
  const image::Mask8* removed = nullptr;
  config::CameraModel camera;
};

enum class TrackStatus { kTracking, kLost, kRecovered };

// Why a frame was declared lost (the values are object_pose_t's LOST_*).
enum class LostReason : int8_t {
  kNone = 0,
  kMaskTooSmall = 1,
  kTooFewInliers = 2,
  kLargeResidual = 3,
};

// What the tracker made of one frame.
struct TrackResult {
  TrackStatus status = TrackStatus::kLost;
  LostReason lost_reason = LostReason::kNone;
  // The object in the camera; when lost, the last pose that was tracked (identity before).
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  // e(t) = ||log(X_CO(t-1)^-1 X_CO(t))||, against the last tracked frame (0 when lost).
  double update_magnitude = 0;
  int mask_px = 0;
  int features = 0;           // keypoints with valid depth on the mask
  int matches = 0;            // correspondences that passed the 3D gate (or the ratio test)
  int inliers = 0;            // of those, within ransac_inlier_m after the optimisation
  double residual_rms_m = 0;  // rms point-to-point distance of the inliers
  // A relocalised pose's agreement with the view (relocalise_min_view_agreement; -1: not
  // checked).
  double view_agreement = -1;
  // The pose the view check refused (diagnostics; valid when view_refused).
  bool view_refused = false;
  Eigen::Isometry3d X_CO_refused = Eigen::Isometry3d::Identity();
  int dense_residuals = 0;  // dense point-to-plane associations in the last solve
  bool pool_keyframe_added = false;
  int pool_keyframes = 0;
  // Times are CPU time of the calling thread (ms).
  // The joint pool optimisation's work in this frame: all of it, or (pool_iterations_per_frame
  // > 0) its set-up when a keyframe joined, a slice of its iterations in the frames after.
  // With pool_join_frames > 0 the optimisation runs on a worker: this is its CPU time, given in
  // the frame that joins it, and pool_join_wait_ms the wall time that frame waited for it.
  double pool_optimisation_ms = 0;
  double pool_join_wait_ms = 0;
  // Where the time went: keypoints and dense points, matching and RANSAC, the frame solve.
  double features_ms = 0, match_ms = 0, optimise_ms = 0;
};

struct FeatureTrackerStats {
  int64_t frames = 0;
  int64_t frames_lost = 0;
  int64_t relocalisations = 0;
  int64_t pool_keyframes_added = 0;
  int64_t pool_optimisations = 0;
  // Updates refused as implausible (max_jump_*, min_keyframe_agreement), relocalised or lost.
  int64_t implausible_updates = 0;
  // Joint pool optimisations whose update was refused (it moved a keyframe past the jump
  // bounds): the pool kept its poses.
  int64_t pool_updates_refused = 0;
  // Relocalised poses refused by the view check (relocalise_min_view_agreement): the frame
  // stays lost. Accepted ones are counted in relocalisations.
  int64_t relocalisations_refused = 0;
};

// The CAD-free tracker (BundleTrack-class, on one CPU core). Per frame:
//   1. keypoints (ORB by default: see feature_tracker.cc for the measurement behind the
//      choice) on the mask's bounding box, back-projected with the registered depth;
//   2. matches to the previous frame and to the frame_keyframes pool keyframes nearest in
//      rotation, kept when the reference point moved by the predicted pose (constant
//      velocity) lies within match_gate_m of the current one;
//   3. RANSAC on 3-point rigid fits (Kabsch), seeded per frame: deterministic;
//   4. Ceres on the current pose: feature point-to-point residuals and dense projective
//      point-to-plane residuals of the subsampled masked depth against the keyframes' depth,
//      Huber losses, a few re-associations;
//   5. loss: too small a mask, too few inliers or too large a residual; the next frames are
//      relocalised against the whole pool (descriptor ratio test, no gate, more RANSAC);
//   6. a tracked frame at least pool_min_rotation_deg from every pool keyframe joins the
//      pool; the pool is then optimised jointly (feature and dense residuals between
//      neighbouring keyframes), the first keyframe fixed — in that frame, or (pool_join_frames)
//      on a worker thread that a fixed later frame joins, so that the result stays
//      deterministic; after a loss the pose may move by at most a few jumps (the object is
//      held: 30 mm, and 10 deg + 2 deg per lost frame) when it is relocalised.
// The object frame O is fixed at the first frame: X_CO(0) has the identity rotation and its
// origin at the centroid of the first frame's masked depth points (inside the object's
// visible shell, near its centre, as Ray-GPIS expects of O's origin). The evaluation aligns
// O to the truth through the first frame's poses.
class FeatureTracker {
 public:
  // @throws config::ConfigError for options the field rules cannot check
  explicit FeatureTracker(const config::FeatureTrackerOptions& options);
  ~FeatureTracker();
  FeatureTracker(const FeatureTracker&) = delete;
  FeatureTracker& operator=(const FeatureTracker&) = delete;

  // @throws image::ImageError when the images' sizes differ from each other or the camera's
  TrackResult Track(const TrackerInput& input);

  // Forgets everything: the next frame defines O again.
  void Reset();

  const FeatureTrackerStats& stats() const { return stats_; }
  int pool_size() const;

  // The keyframe pool as it is now (diagnostics: the bench logs it): each keyframe's frame
  // (0 = the first frame Track saw since construction or Reset) and its current pose.
  struct PoolKeyframe {
    int64_t frame = 0;
    Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  };
  std::vector<PoolKeyframe> pool_keyframes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  FeatureTrackerStats stats_;
};

}  // namespace aurora::tracker
