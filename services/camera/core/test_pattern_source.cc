#include "services/camera/core/test_pattern_source.h"

#include <cmath>

#include "common/geometry/angles.h"

namespace aurora::camera {

TestPatternSource::TestPatternSource(const config::CameraModel& camera, int64_t num_frames)
    : camera_(camera), num_frames_(num_frames) {}

SourceKind TestPatternSource::kind() const { return SourceKind::kTestPattern; }

bool TestPatternSource::Next(int64_t seq, const std::optional<HandSnapshot>&, uint64_t,
                             CameraFrame* out) {
  if (num_frames_ > 0 && seq >= num_frames_) return false;
  *out = Render(seq);
  return true;
}

CameraFrame TestPatternSource::Render(int64_t seq) const {
  const int w = camera_.width_px;
  const int h = camera_.height_px;
  CameraFrame out;
  out.camera = camera_;
  out.color.width = out.depth.width = w;
  out.color.height = out.depth.height = h;
  out.color.data.resize(static_cast<size_t>(w) * h * 3);
  out.depth.data.resize(static_cast<size_t>(w) * h);
  image::Mask8 mask;
  mask.width = w;
  mask.height = h;
  mask.data.assign(static_cast<size_t>(w) * h, 0);

  const double phase =
      geometry::kTwoPi * static_cast<double>(seq % kFramesPerTurn) / kFramesPerTurn;
  const double radius_px = 0.12 * std::min(w, h);
  const double u0 = camera_.cx_px + 0.25 * w * std::cos(phase);
  const double v0 = camera_.cy_px + 0.25 * h * std::sin(phase);
  const auto disc_mm = static_cast<uint16_t>(std::lround(kDiscDepthM * 1000.0));
  const auto background_mm = static_cast<uint16_t>(std::lround(kBackgroundDepthM * 1000.0));

  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const double du = u - u0;
      const double dv = v - v0;
      const bool inside = du * du + dv * dv <= radius_px * radius_px;
      uint8_t* px = &out.color.data[3 * i];
      if (inside) {
        // A checker texture that turns with the disc.
        const double c = std::cos(phase), s = std::sin(phase);
        const int a = static_cast<int>(std::floor((c * du + s * dv) / 8.0));
        const int b = static_cast<int>(std::floor((-s * du + c * dv) / 8.0));
        const bool dark = ((a + b) & 1) != 0;
        px[0] = dark ? 40 : 230;
        px[1] = dark ? 60 : 200;
        px[2] = dark ? 160 : 40;
        out.depth.data[i] = disc_mm;
        mask.data[i] = 255;
      } else {
        px[0] = static_cast<uint8_t>((u + seq) & 0xff);
        px[1] = static_cast<uint8_t>(v & 0xff);
        px[2] = 128;
        out.depth.data[i] = background_mm;
      }
    }
  }
  out.mask = std::move(mask);
  // The disc's frame: centre on its plane, z along the optical axis, turning with phase.
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  X_CO.translation() =
      Eigen::Vector3d((u0 - camera_.cx_px) / camera_.fx_px * kDiscDepthM,
                      (v0 - camera_.cy_px) / camera_.fy_px * kDiscDepthM, kDiscDepthM);
  X_CO.linear() = Eigen::AngleAxisd(phase, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  out.X_CO = X_CO;
  return out;
}

}  // namespace aurora::camera
