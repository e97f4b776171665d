#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "services/camera/proto/camera_options.pb.h"

namespace aurora::camera {

// A rectangle of pixels [u0, u1) x [v0, v1).
struct PixelRect {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  bool empty() const { return u1 <= u0 || v1 <= v0; }
};

// Turns true depth into a Kinect-like measurement (DepthNoiseOptions):
//   z_meas = round_mm(z + b + N(0, sigma0 + sigma_rel z)),   b ~ N(0, bias_sigma) per frame,
// 0 (no return) beyond [min, max] range, at incidence steeper than max_incidence, at random
// dropouts; flying pixels between the two surfaces at depth jumps.
class DepthNoiseModel {
 public:
  DepthNoiseModel(const config::DepthNoiseOptions& options, double depth_min_m, double depth_max_m,
                  bool noise_free);

  // `z_m` (true depth, 0 = nothing) and `cos_incidence` are width*height; only `rect` is
  // written into `out_mm`. Deterministic in `rng`'s state.
  void Apply(const std::vector<float>& z_m, const std::vector<float>& cos_incidence, int width,
             const PixelRect& rect, double bias_m, std::mt19937_64* rng,
             std::vector<uint16_t>* out_mm) const;

  // The per-frame bias b.
  double SampleBias(std::mt19937_64* rng) const;

  double Sigma_m(double z_m) const { return noise_free_ ? 0.0 : sigma0_m_ + sigma_rel_ * z_m; }

 private:
  config::DepthNoiseOptions options_;
  double depth_min_m_, depth_max_m_;
  bool noise_free_;
  double sigma0_m_, sigma_rel_, min_cos_incidence_;
};

// Depth in metres to the 1 mm steps of the sensor (0 stays 0, out of range becomes 0).
uint16_t ToMillimetres(double z_m, double depth_min_m, double depth_max_m);

}  // namespace aurora::camera
