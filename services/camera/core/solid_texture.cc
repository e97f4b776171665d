#include "services/camera/core/solid_texture.h"

#include <algorithm>
#include <cmath>

namespace aurora::mesh {
namespace {

// Evaluated once per rendered pixel: float arithmetic, integer hashing, no allocation.

// Murmur3's 32-bit finaliser: every input bit affects every output bit.
inline uint32_t Mix(uint32_t h) {
  h ^= h >> 16;
  h *= 0x85EBCA6Bu;
  h ^= h >> 13;
  h *= 0xC2B2AE35u;
  h ^= h >> 16;
  return h;
}

// A lattice point's hash: one finaliser over a spread-out combination of the coordinates
// (good enough for colours and noise, and cheap: value noise needs eight per call).
inline uint32_t Hash(int x, int y, int z, uint32_t seed) {
  return Mix(seed ^ (static_cast<uint32_t>(x) * 0x8DA6B343u) ^
             (static_cast<uint32_t>(y) * 0xD8163841u) ^ (static_cast<uint32_t>(z) * 0xCB1AB31Fu));
}

inline float ToUnit(uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }

inline float Smooth(float t) { return t * t * (3 - 2 * t); }

inline float SmoothStep(float edge0, float edge1, float x) {
  return Smooth(std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f));
}

// Trilinear value noise in [0, 1): random values at integer lattice points, smoothly
// interpolated; blobs of about one lattice unit.
float ValueNoise(const Eigen::Vector3f& q, uint32_t seed) {
  const float fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const int x = static_cast<int>(fx), y = static_cast<int>(fy), z = static_cast<int>(fz);
  const float u = Smooth(q.x() - fx), v = Smooth(q.y() - fy), w = Smooth(q.z() - fz);
  auto at = [&](int dx, int dy, int dz) { return ToUnit(Hash(x + dx, y + dy, z + dz, seed)); };
  const float c000 = at(0, 0, 0), c100 = at(1, 0, 0), c010 = at(0, 1, 0), c110 = at(1, 1, 0);
  const float c001 = at(0, 0, 1), c101 = at(1, 0, 1), c011 = at(0, 1, 1), c111 = at(1, 1, 1);
  const float x00 = c000 + u * (c100 - c000);
  const float x10 = c010 + u * (c110 - c010);
  const float x01 = c001 + u * (c101 - c001);
  const float x11 = c011 + u * (c111 - c011);
  const float y0 = x00 + v * (x10 - x00);
  const float y1 = x01 + v * (x11 - x01);
  return y0 + w * (y1 - y0);
}

// A saturated colour of random hue from `h`, with value (brightness) in [v_lo, v_hi].
Eigen::Vector3f RandomColour(uint32_t h, float v_lo, float v_hi) {
  const float hue = ToUnit(h);
  const float saturation = 0.55f + 0.45f * static_cast<float>(h & 15u) / 15.0f;
  const float value = v_lo + (v_hi - v_lo) * static_cast<float>((h >> 4) & 15u) / 15.0f;
  const float r = std::clamp(std::abs(hue * 6 - 3) - 1, 0.0f, 1.0f);
  const float g = std::clamp(2 - std::abs(hue * 6 - 2), 0.0f, 1.0f);
  const float b = std::clamp(2 - std::abs(hue * 6 - 4), 0.0f, 1.0f);
  return value *
         ((1 - saturation) * Eigen::Vector3f::Ones() + saturation * Eigen::Vector3f(r, g, b));
}

// The cell lattice is turned against the object axes (a fixed rotation about an oblique
// axis), so that flat faces aligned with the object frame cut it into irregular polygons
// rather than a plain checkerboard.
const Eigen::Matrix3f& LatticeRotation() {
  static const Eigen::Matrix3f kR =
      (Eigen::Matrix3f() << 0.719429823f, -0.443356435f, 0.534654844f, 0.590264425f, 0.795975590f,
       -0.134204210f, -0.366071905f, 0.412138245f, 0.834346108f)
          .finished();
  return kR;
}

}  // namespace

// A feature size that is not positive falls back to the default rather than dividing by 0.
SolidTexture::SolidTexture(uint32_t seed, double feature_size_m)
    : seed_(seed), feature_size_m_(feature_size_m > 0 ? feature_size_m : 0.004) {}

Eigen::Vector3f SolidTexture::Albedo(const Eigen::Vector3f& p_O) const {
  // Lattice coordinates: one unit per feature, shifted by the seed so that objects differ.
  const uint32_t s = seed_;
  const uint32_t hs = Mix(s ^ 0x68E31DA4u);
  const Eigen::Vector3f offset(static_cast<float>(hs & 511u), static_cast<float>((hs >> 9) & 511u),
                               static_cast<float>((hs >> 18) & 511u));
  const Eigen::Vector3f q =
      LatticeRotation() * p_O * static_cast<float>(1.0 / feature_size_m_) + offset;

  // 1. Cells of random colour, alternately bright and dark (a 3D checker whose parity
  //    guarantees contrast at every cell face); a quarter of them split into a 2×2×2 checker
  //    of two colours for corners at half the scale.
  const Eigen::Vector3f cell_f(std::floor(q.x()), std::floor(q.y()), std::floor(q.z()));
  const Eigen::Vector3i cell = cell_f.cast<int>();
  const Eigen::Vector3f f = q - cell_f;  // in [0, 1)^3
  const uint32_t h = Hash(cell.x(), cell.y(), cell.z(), s);
  int parity = (cell.x() + cell.y() + cell.z()) & 1;
  uint32_t colour_hash = h;
  if ((h & 0x300u) == 0) {
    const int sub = (f.x() >= 0.5f) + (f.y() >= 0.5f) + (f.z() >= 0.5f);
    parity ^= sub & 1;
    colour_hash = Mix(h + static_cast<uint32_t>(sub & 1));
  }
  Eigen::Vector3f albedo =
      parity ? RandomColour(colour_hash, 0.70f, 1.0f) : RandomColour(colour_hash, 0.06f, 0.35f);

  // 2. Coarse blobs (~3 cells) in a colour of their own that invert the checker's
  //    brightness, with sharp edges and a dark contour line beside them: curved edges
  //    across the straight ones.
  const Eigen::Vector3f qb = 0.37f * q + Eigen::Vector3f(17.3f, 5.1f, 11.7f);
  const float blob = ValueNoise(qb, s ^ 0x9E3779B9u);
  if (blob > 0.60f) {
    const uint32_t hb =
        Hash(static_cast<int>(std::floor(qb.x())), static_cast<int>(std::floor(qb.y())),
             static_cast<int>(std::floor(qb.z())), s ^ 0x7F4A7C15u);
    const Eigen::Vector3f blob_colour =
        parity ? RandomColour(hb, 0.05f, 0.25f) : RandomColour(hb, 0.75f, 1.0f);
    albedo += SmoothStep(0.60f, 0.63f, blob) * (blob_colour - albedo);
  }
  if (std::abs(blob - 0.45f) < 0.012f) albedo *= 0.1f;

  // 3. Fine speckles (~half a cell): dark and light spots.
  const float speckle = ValueNoise(1.9f * q, s ^ 0x85EBCA6Bu);
  if (speckle > 0.74f) {
    albedo *= 0.2f;
  } else if (speckle < 0.18f) {
    albedo += 0.7f * (Eigen::Vector3f::Ones() - albedo);
  }

  // 4. Thin dark lines along the cell faces.
  const Eigen::Vector3f to_face = f.cwiseMin(Eigen::Vector3f::Ones() - f);
  if (to_face.minCoeff() < 0.05f) albedo *= 0.15f;

  return albedo.cwiseMax(0.0f).cwiseMin(1.0f);
}

}  // namespace aurora::mesh
