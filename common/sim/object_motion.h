#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <string>

#include "common/sim/hand_model.h"

namespace aurora::sim {

// How the simulated hand moves the object (the sim hand maps its SimHandOptions here).
// All slip is zero by default: exact rotation about the commanded axis.
struct ObjectMotionOptions {
  double rotation_rate_deg_s = 30;
  // Per segment, the axis is tilted from the commanded one by a random angle with this RMS
  // (its two components across the axis are N(0, wobble / sqrt 2)), in a random direction.
  double axis_wobble_deg = 0;
  // Per segment, the rate is rotation_rate * (1 + N(0, rate_jitter)), never below 0.
  double rate_jitter = 0;
  // Random walk of the object's centre while rotating: the displacement along each axis
  // after t seconds has standard deviation drift_mm_per_s * sqrt(t / 1 s) mm.
  double drift_mm_per_s = 0;
  // Sudden slips while rotating: Poisson events at this rate; each adds a rotation about a
  // random axis through the centre by an angle uniform in [0.5, 1.5] x slip_rotation_deg and
  // a jump in a random direction of length uniform in [0.5, 1.5] x slip_translation_mm.
  double slip_rate_hz = 0;
  double slip_rotation_deg = 0;
  double slip_translation_mm = 0;
  uint64_t seed = 1;
};

// The axis-conditioned rotation executor of the sim hand: the object turns about the
// commanded palm-frame axis through its own centre (the origin of O) for one segment, with
// seeded slip. Deterministic for a seed and a sequence of calls. Plain C++, no bus.
class ObjectMotion {
 public:
  ObjectMotion(const ObjectMotionOptions& options, const Eigen::Isometry3d& X_WO_initial);

  // Starts a segment about `axis` for `duration_s` (> 0), from the current pose; a segment
  // in progress is replaced. kStop is Stop().
  void StartSegment(Axis axis, double duration_s);
  // Ends the segment in progress now (the object stays where it is).
  void Stop();
  // Advances time by `dt_s`; the object moves only while a segment runs (to its end).
  void Step(double dt_s);

  const Eigen::Isometry3d& X_WO() const { return m_.X_WO; }
  // The commanded axis of the current or last segment; kStop before any and after Stop().
  Axis axis() const { return m_.axis; }
  bool rotating() const { return m_.rotating; }
  // Share of the current/last segment's duration done, 0..1.
  double segment_progress() const;
  // The last segment ran its full duration.
  bool segment_done() const { return m_.done; }
  double segment_elapsed_s() const { return m_.elapsed_s; }
  double segment_duration_s() const { return m_.duration_s; }

  // The segment's actual axis (with its wobble) and rate (with its jitter), and the slips
  // so far: for tests and logs.
  const Eigen::Vector3d& segment_axis_W() const { return m_.axis_W; }
  double segment_rate_rad_s() const { return m_.rate_rad_s; }
  int64_t slip_count() const { return m_.slip_count; }

  // What moves: the object, the segment in progress, the slips so far.
  struct Motion {
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    Axis axis = Axis::kStop;
    bool rotating = false;
    bool done = false;
    double elapsed_s = 0;
    double duration_s = 0;
    Eigen::Vector3d axis_W = Eigen::Vector3d::Zero();
    double rate_rad_s = 0;
    double next_slip_in_s = 0;
    int64_t slip_count = 0;
  };
  // Everything that moves: a simulated hand restarted from its checkpoint goes on from here
  // (the object where it was, the segment in progress, the same slip stream).
  struct State : Motion {
    // The generator: seeded with rng_seed, then rng_draws draws (a few bytes instead of the
    // ~6 KB of its text state). `rng`, the state as operator<< writes it, is used instead
    // when not empty (a state saved before the draws were counted, and what Save() writes
    // after restoring one).
    uint64_t rng_seed = 0;
    int64_t rng_draws = -1;  // -1: none
    std::string rng;
  };
  // Generators at most this many draws from their seed are restored (discard takes ~1 s).
  static constexpr int64_t kMaxRestoredDraws = 1'000'000'000;
  State Save() const;
  // @throws std::invalid_argument when `state` holds no generator state (`rng` not one,
  // rng_draws outside 0..kMaxRestoredDraws); then nothing changes.
  void Restore(const State& state);

 private:
  double Uniform();  // [0, 1)
  double Normal();   // N(0, 1)
  Eigen::Vector3d RandomUnitVector();
  double DrawSlipWait_s();
  void Slip();

  const ObjectMotionOptions options_;
  // Our own uniform/normal draws from the raw 64-bit stream: libstdc++ and libc++
  // distributions differ, this does not.
  std::mt19937_64 rng_;
  uint64_t rng_seed_;
  int64_t rng_draws_ = 0;    // draws since rng_seed_ ...
  bool rng_counted_ = true;  // ... unless restored from a text state
  Motion m_;                 // (what Save and Restore copy whole)
};

}  // namespace aurora::sim
