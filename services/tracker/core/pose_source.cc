#include "services/tracker/core/pose_source.h"

#include <cmath>
#include <random>

#include "common/geometry/angles.h"

namespace aurora::tracker {

std::optional<Eigen::Isometry3d> TruePoseSource::Estimate(const PoseInput& input) {
  return input.X_CO_true;
}
PoseSourceKind TruePoseSource::kind() const { return PoseSourceKind::kTrue; }

NoisyTruePoseSource::NoisyTruePoseSource(const config::PoseNoiseOptions& options) {
  std::mt19937_64 rng(options.seed());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double sigma_axis[2] = {geometry::DegToRad(options.rotation_sigma_deg()) / std::sqrt(3.0),
                                options.translation_sigma_mm() / 1000.0 / std::sqrt(3.0)};
  const double omega0 = 1.0 / options.correlation_time_s();
  for (int c = 0; c < 6; ++c) {
    for (Term& t : terms_[c]) {
      // kTerms sinusoids of rms A / sqrt(2) each: A = sigma sqrt(2 / kTerms).
      t.amplitude = sigma_axis[c / 3] * std::sqrt(2.0 / kTerms);
      t.omega_rad_s = omega0 * (0.5 + unit(rng));
      t.phase_rad = geometry::kTwoPi * unit(rng);
    }
  }
}

PoseSourceKind NoisyTruePoseSource::kind() const { return PoseSourceKind::kTrueNoise; }

Eigen::Isometry3d NoisyTruePoseSource::Error(double t_s) const {
  double e[6];
  for (int c = 0; c < 6; ++c) {
    e[c] = 0;
    for (const Term& t : terms_[c])
      e[c] += t.amplitude * std::sin(t.omega_rad_s * t_s + t.phase_rad);
  }
  const Eigen::Vector3d rot(e[0], e[1], e[2]);
  Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
  if (rot.norm() > 0)
    E.linear() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).toRotationMatrix();
  E.translation() = Eigen::Vector3d(e[3], e[4], e[5]);
  return E;
}

std::optional<Eigen::Isometry3d> NoisyTruePoseSource::Estimate(const PoseInput& input) {
  if (!input.X_CO_true) return std::nullopt;
  if (!first_utime_) first_utime_ = input.utime;
  return *input.X_CO_true * Error((input.utime - *first_utime_) * 1e-6);
}

TrackerPoseSource::TrackerPoseSource(const config::FeatureTrackerOptions& options)
    : tracker_(options) {}

PoseSourceKind TrackerPoseSource::kind() const { return PoseSourceKind::kTracker; }

std::optional<Eigen::Isometry3d> TrackerPoseSource::Estimate(const PoseInput& input) {
  TrackerInput in;
  in.color = input.color;
  in.depth = input.depth;
  in.mask = input.mask;
  in.removed = input.removed;
  in.camera = input.camera;
  last_ = tracker_.Track(in);
  if (last_.status == TrackStatus::kLost) return std::nullopt;
  return last_.X_CO;
}

std::unique_ptr<PoseSource> MakePoseSource(const config::TrackerOptions& options) {
  if (options.pose_source() == config::TrackerOptions::FEATURE_TRACKER) {
    return std::make_unique<TrackerPoseSource>(options.feature_tracker());
  }
  if (options.pose_source() == config::TrackerOptions::TRUE_NOISE) {
    return std::make_unique<NoisyTruePoseSource>(options.pose_noise());
  }
  return std::make_unique<TruePoseSource>();
}

}  // namespace aurora::tracker
