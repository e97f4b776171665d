#pragma once

#include <cstdint>

#include "services/camera/core/camera_source.h"

namespace aurora::camera {

// A synthetic scene with exact truth, for bus and bandwidth checks: a textured disc (the
// "object") circling in front of a background plane. Frame `seq` is a pure function of seq.
class TestPatternSource : public CameraSource {
 public:
  explicit TestPatternSource(const config::CameraModel& camera, int64_t num_frames = 0);

  CameraFrame Render(int64_t seq) const;
  bool Next(int64_t seq, const std::optional<HandSnapshot>&, uint64_t, CameraFrame* out) override;
  SourceKind kind() const override;
  int64_t size() const override { return num_frames_ > 0 ? num_frames_ : -1; }

  static constexpr double kBackgroundDepthM = 0.80;
  static constexpr double kDiscDepthM = 0.60;
  static constexpr int kFramesPerTurn = 90;

 private:
  config::CameraModel camera_;
  int64_t num_frames_;
};

}  // namespace aurora::camera
