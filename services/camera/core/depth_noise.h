#pragma once

#include <array>
#include <cstdint>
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
//
// The draws are counter-based: pixel i of a frame with seed s gets the 64-bit hash
// splitmix64(s' + i gamma) (s' the frame's pixel stream), whose top 12 bits pick N(0, 1) from
// an inverse-CDF table and whose low 32 bits are the pixel's uniform. A pixel's noise
// depends only on (seed, pixel), not on which pixels were drawn before it: deterministic,
// and a few nanoseconds a pixel instead of a Gaussian from a Mersenne twister.
class DepthNoiseModel {
 public:
  DepthNoiseModel(const config::DepthNoiseOptions& options, double depth_min_m, double depth_max_m,
                  bool noise_free);

  // `z_m` (true depth, 0 = nothing) and `cos_incidence` are width*height; only `rect` is
  // written into `out_mm`. A function of (inputs, bias_m, noise_seed).
  void Apply(const std::vector<float>& z_m, const std::vector<float>& cos_incidence, int width,
             const PixelRect& rect, double bias_m, uint64_t noise_seed,
             std::vector<uint16_t>* out_mm) const;

  // The per-frame bias b of the frame with this seed.
  double SampleBias(uint64_t noise_seed) const;

  // N(0, 1) for a 64-bit hash: the top 12 bits pick one of 4096 equiprobable quantiles
  // (mid-points, scaled to unit variance; the tails end at 3.5 sigma).
  static double UnitNormal(uint64_t hash);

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
