#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>

#include "common/config/rig_calibration.h"
#include "common/image/image.h"
#include "services/tracker/core/feature_tracker.h"
#include "services/tracker/proto/tracker_options.pb.h"

namespace aurora::tracker {

// What a pose source sees of a frame. The images (not owned, valid during Estimate) are set
// only for a source whose NeedsImages() is true: colour and depth registered, both with the
// pinhole model `camera` (the frame's depth intrinsics), and the object's mask (null: none).
struct PoseInput {
  int64_t utime = 0;
  int64_t seq = 0;
  std::optional<Eigen::Isometry3d> X_CO_true;
  const image::Rgb8* color = nullptr;
  const image::Depth16* depth = nullptr;
  const image::Mask8* mask = nullptr;
  const image::Mask8* removed = nullptr;  // removed as the hand's (TrackerInput::removed)
  config::CameraModel camera;
};

// Which source made a pose (the tracker adapter maps it to object_pose_t POSE_SOURCE_*).
enum class PoseSourceKind : int8_t { kTrue = 1, kTrueNoise = 2, kTracker = 3 };

// Where the object pose comes from: the truth, the truth with perturbations, later the
// CAD-free tracker. nullopt = no pose (tracking lost).
class PoseSource {
 public:
  virtual ~PoseSource() = default;
  virtual std::optional<Eigen::Isometry3d> Estimate(const PoseInput& input) = 0;
  virtual PoseSourceKind kind() const = 0;
  // Whether Estimate needs the images of PoseInput (decoding them costs).
  virtual bool NeedsImages() const { return false; }
  // The CAD-free tracker's account of the last Estimate (null for the other sources).
  virtual const TrackResult* last_result() const { return nullptr; }
  virtual const FeatureTrackerStats* tracker_stats() const { return nullptr; }
  // A new frame sequence (the camera restarted): forget the past.
  virtual void Reset() {}
};

class TruePoseSource : public PoseSource {
 public:
  std::optional<Eigen::Isometry3d> Estimate(const PoseInput& input) override;
  PoseSourceKind kind() const override;
};

// The truth times a smooth seeded error E(t) (applied in the object frame: X_CO_true * E).
// Each of the six error coordinates (rotation vector, translation) is a sum of kTerms
// sinusoids with seeded random phases and frequencies in [0.5, 1.5] / (2 pi tau): its rms is
// the configured sigma (split evenly over the three axes), it changes little from frame to
// frame as a drifting tracker's error does, and it is a pure function of the time since the
// first frame — the same for any frame order or rate.
class NoisyTruePoseSource : public PoseSource {
 public:
  explicit NoisyTruePoseSource(const config::PoseNoiseOptions& options);
  std::optional<Eigen::Isometry3d> Estimate(const PoseInput& input) override;
  PoseSourceKind kind() const override;

  // The error at `t_s` after the first frame.
  Eigen::Isometry3d Error(double t_s) const;

  static constexpr int kTerms = 4;

 private:
  struct Term {
    double amplitude, omega_rad_s, phase_rad;
  };
  Term terms_[6][kTerms];
  std::optional<int64_t> first_utime_;
};

// The CAD-free tracker (FeatureTracker) as a pose source: nullopt when it declares the frame
// lost (last_result() says why).
class TrackerPoseSource : public PoseSource {
 public:
  explicit TrackerPoseSource(const config::FeatureTrackerOptions& options);
  std::optional<Eigen::Isometry3d> Estimate(const PoseInput& input) override;
  PoseSourceKind kind() const override;
  bool NeedsImages() const override { return true; }
  const TrackResult* last_result() const override { return &last_; }
  const FeatureTrackerStats* tracker_stats() const override { return &tracker_.stats(); }
  void Reset() override { tracker_.Reset(); }

 private:
  FeatureTracker tracker_;
  TrackResult last_;
};

std::unique_ptr<PoseSource> MakePoseSource(const config::TrackerOptions& options);

}  // namespace aurora::tracker
