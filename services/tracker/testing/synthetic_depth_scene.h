#pragma once

// For tests: depth images of a known scene (spheres as the object or distractors, the hand's
// links at given joints, a wall) ray cast through the rig's pinhole model, with the truth
// mask of the object. No noise: tests add what they test.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/config/rig_calibration.h"
#include "common/image/image.h"
#include "common/sim/hand_model.h"

namespace aurora::tracker::synthetic {

struct Sphere {
  Eigen::Vector3d centre_W;
  double radius_m;
  bool is_object;
};

struct SyntheticFrame {
  image::Depth16 depth;
  image::Mask8 mask_true;  // 255 where an object sphere is the first surface
  image::Mask8 hand_true;  // 255 where a hand link is the first surface
};

// Ray parameter of the first hit of o + t d (t > 0) with a sphere; infinity when none.
inline double HitSphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Sphere& s) {
  const Eigen::Vector3d oc = o - s.centre_W;
  const double a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - s.radius_m * s.radius_m;
  const double disc = b * b - a * c;
  if (disc < 0) return std::numeric_limits<double>::infinity();
  const double t = (-b - std::sqrt(disc)) / a;
  return t > 0 ? t : std::numeric_limits<double>::infinity();
}

// The same for an oriented box (slabs).
inline double HitBox(const Eigen::Vector3d& o_W, const Eigen::Vector3d& d_W, const sim::Box& box) {
  const Eigen::Isometry3d X_BW = box.X_WB.inverse();
  const Eigen::Vector3d o = X_BW * o_W, d = X_BW.linear() * d_W;
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double h = box.half_extents_m[k];
    if (std::abs(d[k]) < 1e-12) {
      if (std::abs(o[k]) > h) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (-h - o[k]) / d[k], b = (h - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0 > 0 ? t0 : std::numeric_limits<double>::infinity();
}

// Depth (mm) along the camera's z, pixel centres as the sim renderer casts them; the wall is
// the plane z_C = wall_z_m.
inline SyntheticFrame RenderSyntheticFrame(const config::Rig& rig,
                                           const std::vector<Sphere>& spheres,
                                           const std::vector<sim::Box>& links,
                                           double wall_z_m = 1.0) {
  const config::CameraModel& k = rig.camera;
  SyntheticFrame f;
  f.depth.width = f.mask_true.width = f.hand_true.width = k.width_px;
  f.depth.height = f.mask_true.height = f.hand_true.height = k.height_px;
  const size_t n = static_cast<size_t>(k.width_px) * k.height_px;
  f.depth.data.assign(n, 0);
  f.mask_true.data.assign(n, 0);
  f.hand_true.data.assign(n, 0);
  const Eigen::Vector3d o_W = rig.X_WC.translation();
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const Eigen::Vector3d d_C((u + 0.5 - k.cx_px) / k.fx_px, (v + 0.5 - k.cy_px) / k.fy_px, 1.0);
      const Eigen::Vector3d d_W = rig.X_WC.linear() * d_C;
      double t = wall_z_m;  // d_C.z() = 1: the ray parameter is the depth
      int what = 0;         // 0 wall, 1 object, 2 hand
      for (const Sphere& s : spheres) {
        const double ts = HitSphere(o_W, d_W, s);
        if (ts < t) {
          t = ts;
          what = s.is_object ? 1 : 0;
        }
      }
      for (const sim::Box& b : links) {
        const double tb = HitBox(o_W, d_W, b);
        if (tb < t) {
          t = tb;
          what = 2;
        }
      }
      const size_t i = static_cast<size_t>(v) * k.width_px + u;
      f.depth.data[i] = static_cast<uint16_t>(std::lround(1e3 * t));
      if (what == 1) f.mask_true.data[i] = 255;
      if (what == 2) f.hand_true.data[i] = 255;
    }
  }
  return f;
}

}  // namespace aurora::tracker::synthetic
