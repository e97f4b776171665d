#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace aurora::mesh {

// A procedural solid (3D) texture: the albedo at any point of the object frame, so no UV
// mapping is needed. Rich in corners and blobs at a few-mm scale so that feature trackers
// find keypoints on a few-cm object seen from ~0.5 m. Deterministic in (seed, point).
class SolidTexture {
 public:
  explicit SolidTexture(uint32_t seed, double feature_size_m = 0.004);

  // Linear RGB in [0, 1].
  Eigen::Vector3f Albedo(const Eigen::Vector3f& p_O) const;

 private:
  uint32_t seed_;
  double feature_size_m_;
};

}  // namespace aurora::mesh
