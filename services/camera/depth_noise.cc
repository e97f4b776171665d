#include "services/camera/depth_noise.h"

#include <cmath>

namespace aurora::camera {

uint16_t ToMillimetres(double z_m, double depth_min_m, double depth_max_m) {
  if (!(z_m >= depth_min_m) || !(z_m <= depth_max_m)) return 0;
  return static_cast<uint16_t>(std::lround(z_m * 1000.0));
}

DepthNoiseModel::DepthNoiseModel(const config::DepthNoiseOptions& options, double depth_min_m,
                                 double depth_max_m, bool noise_free)
    : options_(options),
      depth_min_m_(depth_min_m),
      depth_max_m_(depth_max_m),
      noise_free_(noise_free),
      sigma0_m_(options.sigma0_mm() / 1000.0),
      sigma_rel_(options.sigma_rel()),
      min_cos_incidence_(std::cos(options.max_incidence_deg() * M_PI / 180.0)) {}

double DepthNoiseModel::SampleBias(std::mt19937_64* rng) const {
  if (noise_free_ || options_.bias_sigma_mm() <= 0) return 0.0;
  return std::normal_distribution<double>(0.0, options_.bias_sigma_mm() / 1000.0)(*rng);
}

void DepthNoiseModel::Apply(const std::vector<float>& z_m, const std::vector<float>& cos_incidence,
                            int width, const PixelRect& rect, double bias_m,
                            std::mt19937_64* rng, std::vector<uint16_t>* out_mm) const {
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double jump = options_.flying_pixel_jump_m();
  const int height = static_cast<int>(z_m.size()) / width;
  for (int v = rect.v0; v < rect.v1; ++v) {
    for (int u = rect.u0; u < rect.u1; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      double z = z_m[i];
      if (noise_free_) {
        (*out_mm)[i] = z > 0 && cos_incidence[i] >= min_cos_incidence_
                           ? ToMillimetres(z, depth_min_m_, depth_max_m_)
                           : 0;
        continue;
      }
      // One draw per pixel in a fixed order, whatever the outcome: determinism.
      const double n = unit_normal(*rng);
      const double r = uniform(*rng);
      if (z <= 0 || cos_incidence[i] < min_cos_incidence_ || r < options_.dropout_prob()) {
        (*out_mm)[i] = 0;
        continue;
      }
      // Flying pixel: the largest jump to a 4-neighbour that is farther away.
      double far_z = 0;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= width || vv >= height) continue;
        const double zn = z_m[static_cast<size_t>(vv) * width + uu];
        if (zn - z > jump && zn > far_z) far_z = zn;
      }
      if (far_z > 0 && r < options_.dropout_prob() + options_.flying_pixel_prob()) {
        // Mixed return: somewhere between the two surfaces (r is uniform on this branch).
        const double s = (r - options_.dropout_prob()) / options_.flying_pixel_prob();
        z = z + s * (far_z - z);
      }
      z += bias_m + Sigma_m(z) * n;
      (*out_mm)[i] = ToMillimetres(z, depth_min_m_, depth_max_m_);
    }
  }
}

}  // namespace aurora::camera
