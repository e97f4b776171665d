#include "services/camera/core/depth_noise.h"

#include <cmath>

#include "common/geometry/angles.h"
#include "common/sim/sim_scene.h"

namespace aurora::camera {
namespace {

constexpr int kQuantileBits = 12;
constexpr int kQuantiles = 1 << kQuantileBits;
constexpr uint64_t kGolden = 0x9E3779B97F4A7C15ULL;
// Streams of a frame's seed: the bias, and the pixels.
constexpr uint64_t kBiasStream = 0xb1a5b1a5b1a5b1a5ULL;
constexpr uint64_t kPixelStream = 0x9e1f9e1f9e1f9e1fULL;

// Phi^-1((i + 1/2) / N) for i < N, by bisection on Phi(x) = erfc(-x / sqrt 2) / 2, then scaled
// so that the N values have variance 1 (the mid-points alone fall ~0.3 % short).
std::array<float, kQuantiles> MakeQuantileTable() {
  std::array<double, kQuantiles> q{};
  for (int i = 0; i < kQuantiles / 2; ++i) {
    const double p = (i + 0.5) / kQuantiles;
    double lo = -10, hi = 0;
    for (int k = 0; k < 80; ++k) {
      const double mid = 0.5 * (lo + hi);
      (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
    }
    q[i] = 0.5 * (lo + hi);
    q[kQuantiles - 1 - i] = -q[i];  // symmetric: mean exactly 0
  }
  double sum_sq = 0;
  for (double x : q) sum_sq += x * x;
  const double scale = 1.0 / std::sqrt(sum_sq / kQuantiles);
  std::array<float, kQuantiles> table{};
  for (int i = 0; i < kQuantiles; ++i) table[i] = static_cast<float>(scale * q[i]);
  return table;
}

const std::array<float, kQuantiles>& QuantileTable() {
  static const std::array<float, kQuantiles> table = MakeQuantileTable();
  return table;
}

}  // namespace

double DepthNoiseModel::UnitNormal(uint64_t hash) {
  return QuantileTable()[hash >> (64 - kQuantileBits)];
}

uint16_t ToMillimetres(double z_m, double depth_min_m, double depth_max_m) {
  if (!(z_m >= depth_min_m) || !(z_m <= depth_max_m)) return 0;
  // Rounding half up by truncation: z >= 0 here, and inlined (std::lround is a libm call,
  // 2 % of an episode).
  return static_cast<uint16_t>(z_m * 1000.0 + 0.5);
}

DepthNoiseModel::DepthNoiseModel(const config::DepthNoiseOptions& options, double depth_min_m,
                                 double depth_max_m, bool noise_free)
    : options_(options),
      depth_min_m_(depth_min_m),
      depth_max_m_(depth_max_m),
      noise_free_(noise_free),
      sigma0_m_(options.sigma0_mm() / 1000.0),
      sigma_rel_(options.sigma_rel()),
      min_cos_incidence_(std::cos(geometry::DegToRad(options.max_incidence_deg()))) {}

double DepthNoiseModel::SampleBias(uint64_t noise_seed) const {
  if (noise_free_ || options_.bias_sigma_mm() <= 0) return 0.0;
  return options_.bias_sigma_mm() / 1000.0 * UnitNormal(sim::SplitMix64(noise_seed ^ kBiasStream));
}

void DepthNoiseModel::Apply(const std::vector<float>& z_m, const std::vector<float>& cos_incidence,
                            int width, const PixelRect& rect, double bias_m, uint64_t noise_seed,
                            std::vector<uint16_t>* out_mm) const {
  const std::array<float, kQuantiles>& quantiles = QuantileTable();
  const uint64_t pixel_seed = sim::SplitMix64(noise_seed ^ kPixelStream);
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
      // This pixel's draws, whatever the outcome.
      const uint64_t hash = sim::SplitMix64(pixel_seed + kGolden * i);
      const double n = quantiles[hash >> (64 - kQuantileBits)];
      const double r = static_cast<double>(hash & 0xFFFFFFFFu) * 0x1p-32;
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
