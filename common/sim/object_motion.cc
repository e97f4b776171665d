#include "common/sim/object_motion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "common/geometry/angles.h"

namespace aurora::sim {
namespace {

using geometry::DegToRad;
using geometry::kTwoPi;
// Segment ends within this of its duration count as reached (sums of dt round off).
constexpr double kTimeEpsilon_s = 1e-9;

}  // namespace

ObjectMotion::ObjectMotion(const ObjectMotionOptions& options,
                           const Eigen::Isometry3d& X_WO_initial)
    : options_(options), rng_(options.seed), rng_seed_(options.seed), m_{X_WO_initial} {}

double ObjectMotion::Uniform() {
  ++rng_draws_;
  return static_cast<double>(rng_() >> 11) * (1.0 / 9007199254740992.0);  // 53 bits
}

// Box-Muller, one value per call (no cached second value: a call sequence is a stream).
double ObjectMotion::Normal() {
  const double u1 = 1.0 - Uniform();  // (0, 1]
  const double u2 = Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

Eigen::Vector3d ObjectMotion::RandomUnitVector() {
  const double z = 2.0 * Uniform() - 1.0;
  const double phi = kTwoPi * Uniform();
  const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Eigen::Vector3d(rho * std::cos(phi), rho * std::sin(phi), z);
}

double ObjectMotion::DrawSlipWait_s() {
  if (options_.slip_rate_hz <= 0) return std::numeric_limits<double>::infinity();
  return -std::log(1.0 - Uniform()) / options_.slip_rate_hz;  // exponential waiting time
}

void ObjectMotion::StartSegment(Axis axis, double duration_s) {
  if (axis == Axis::kStop) {
    Stop();
    return;
  }
  if (!(duration_s > 0)) throw std::invalid_argument("ObjectMotion: segment duration must be > 0");
  m_.axis = axis;
  m_.rotating = true;
  m_.done = false;
  m_.elapsed_s = 0;
  m_.duration_s = duration_s;

  // Axis wobble: a tilt vector across the commanded axis a, tilt angle = its length.
  const Eigen::Vector3d a = AxisDirection_W(axis);
  const Eigen::Vector3d u = a.unitOrthogonal();
  const Eigen::Vector3d v = a.cross(u);
  const double sigma = DegToRad(options_.axis_wobble_deg) / std::sqrt(2.0);
  const double tilt_u = Normal();  // separate statements: a fixed order of draws
  const double tilt_v = Normal();
  const Eigen::Vector3d tilt = sigma * (tilt_u * u + tilt_v * v);
  m_.axis_W = a;
  if (tilt.norm() > 0) m_.axis_W = Eigen::AngleAxisd(tilt.norm(), a.cross(tilt).normalized()) * a;

  m_.rate_rad_s = std::max(
      0.0, DegToRad(options_.rotation_rate_deg_s) * (1.0 + options_.rate_jitter * Normal()));
  m_.next_slip_in_s = DrawSlipWait_s();
}

ObjectMotion::State ObjectMotion::Save() const {
  State s;
  static_cast<Motion&>(s) = m_;
  if (rng_counted_) {
    s.rng_seed = rng_seed_;
    s.rng_draws = rng_draws_;
  } else {
    std::ostringstream rng;
    rng << rng_;
    s.rng = rng.str();
  }
  return s;
}

void ObjectMotion::Restore(const State& s) {
  std::mt19937_64 rng;
  if (!s.rng.empty()) {
    std::istringstream in(s.rng);
    in >> rng;
    if (in.fail())
      throw std::invalid_argument("ObjectMotion: not a generator state: '" + s.rng + "'");
  } else if (s.rng_draws >= 0 && s.rng_draws <= kMaxRestoredDraws) {
    rng.seed(s.rng_seed);
    rng.discard(static_cast<unsigned long long>(s.rng_draws));
  } else {
    throw std::invalid_argument("ObjectMotion: no generator state (rng_draws " +
                                std::to_string(s.rng_draws) + ", allowed 0.." +
                                std::to_string(kMaxRestoredDraws) + ", and no text state)");
  }
  rng_ = rng;
  rng_counted_ = s.rng.empty();
  rng_seed_ = s.rng_seed;
  rng_draws_ = rng_counted_ ? s.rng_draws : 0;
  m_ = s;  // the Motion part
}

void ObjectMotion::Stop() {
  m_.rotating = false;
  m_.done = false;
  m_.axis = Axis::kStop;
}

double ObjectMotion::segment_progress() const {
  if (m_.duration_s <= 0) return 0;
  return std::clamp(m_.elapsed_s / m_.duration_s, 0.0, 1.0);
}

void ObjectMotion::Slip() {
  ++m_.slip_count;
  if (options_.slip_rotation_deg > 0) {
    const double angle = DegToRad((0.5 + Uniform()) * options_.slip_rotation_deg);
    const Eigen::Vector3d k = RandomUnitVector();
    m_.X_WO.linear() = Eigen::AngleAxisd(angle, k).matrix() * m_.X_WO.linear();
  }
  if (options_.slip_translation_mm > 0) {
    const double length_m = (0.5 + Uniform()) * options_.slip_translation_mm * 1e-3;
    m_.X_WO.translation() += length_m * RandomUnitVector();
  }
}

void ObjectMotion::Step(double dt_s) {
  if (!m_.rotating || !(dt_s > 0)) return;
  const double dt = std::min(dt_s, m_.duration_s - m_.elapsed_s);
  if (dt > 0) {
    // The rotation about axis_W through the object's centre: R_WO <- R(axis, rate dt) R_WO,
    // the centre (origin of O) unchanged.
    m_.X_WO.linear() = Eigen::AngleAxisd(m_.rate_rad_s * dt, m_.axis_W).matrix() * m_.X_WO.linear();
    if (options_.drift_mm_per_s > 0) {
      const double sigma_m = options_.drift_mm_per_s * 1e-3 * std::sqrt(dt);
      const double dx = Normal(), dy = Normal(), dz = Normal();
      m_.X_WO.translation() += sigma_m * Eigen::Vector3d(dx, dy, dz);
    }
    m_.next_slip_in_s -= dt;
    while (m_.next_slip_in_s <= 0) {
      Slip();
      m_.next_slip_in_s += DrawSlipWait_s();
    }
    m_.elapsed_s += dt;
  }
  if (m_.elapsed_s >= m_.duration_s - kTimeEpsilon_s) {
    m_.elapsed_s = m_.duration_s;
    m_.rotating = false;
    m_.done = true;
  }
}

}  // namespace aurora::sim
