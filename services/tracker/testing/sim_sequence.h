#pragma once

// For tests and the tracker bench: an RGB-D sequence of the project's own sim rig (the sim
// renderer with its depth noise, an object of the library held by the hand model, turned by
// the sim's object motion, the fingers gaiting), and the tracking errors against the truth
// after the first-frame alignment of DESIGN.md §7.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/config/rig_calibration.h"
#include "common/mesh/object_library.h"
#include "common/sim/hand_model.h"
#include "common/sim/object_motion.h"
#include "common/sim/sim_scene.h"
#include "services/camera/core/sim_renderer.h"

namespace aurora::tracker::simseq {

struct SimSegment {
  sim::Axis axis = sim::Axis::kPosZ;
  double duration_s = 2;
};

struct SimSequenceOptions {
  std::string object = "cube";
  // Scaled to this largest side (m) when > 0 (user meshes: docs/meshes/*.obj are in their
  // own units, e.g. the torus 2.7 across), as `aurora-run --object-size-m` does.
  double object_size_m = 0;
  std::vector<SimSegment> segments = {{sim::Axis::kPosZ, 2}, {sim::Axis::kNegX, 2}};
  double frame_rate_hz = 30;
  double gait_period_s = 1.5;
  bool uniform_albedo = false;
  bool noise_free = false;  // no depth noise (diagnostics)
  // The renderer's noise and the motion's slip (motion.seed is not used).
  uint64_t seed = 1;
  // The rate, the slip and the executor's imperfections (config/hand_lockstep.pbtxt's sim
  // block has 3 deg, 0.1, 0.3 mm/s; hand::ToObjectMotionOptions maps it).
  sim::ObjectMotionOptions motion;
};

// Renders the frames one by one (Next), from the hold pose at the start.
class SimSequence {
 public:
  SimSequence(const config::Rig& rig, const SimSequenceOptions& options)
      : options_(options),
        object_(mesh::MakeObject(options.object, options.object_size_m)),
        hand_(sim::BoundingRadius(object_.mesh)),
        motion_(MotionOptions(options), Start(hand_)) {
    config::SimCameraOptions camera;
    camera.set_sim_scene_file("unused");
    camera.set_uniform_albedo(options.uniform_albedo);
    camera.set_noise_free(options.noise_free);
    renderer_ = std::make_unique<camera::SimRenderer>(rig, object_, hand_, camera);
    int n = 0;
    for (const SimSegment& s : options.segments)
      n += static_cast<int>(std::lround(s.duration_s * options.frame_rate_hz));
    frames_ = n;
  }

  int frames() const { return frames_; }
  const sim::HandModel& hand() const { return hand_; }

  // Frame i (called with i = 0, 1, ... in order): its images and truth, and the joints.
  void Next(camera::SimFrame* out, sim::JointVector* q) {
    const double dt = 1.0 / options_.frame_rate_hz;
    if (index_ > 0) {
      // Advance to this frame's time, starting the next segment when one ends.
      if (!motion_.rotating() && segment_ < static_cast<int>(options_.segments.size())) {
        motion_.StartSegment(options_.segments[segment_].axis,
                             options_.segments[segment_].duration_s);
        ++segment_;
      }
      motion_.Step(dt);
    } else {
      motion_.StartSegment(options_.segments[0].axis, options_.segments[0].duration_s);
      segment_ = 1;
    }
    *q = hand_.GaitJoints(motion_.axis(),
                          2 * M_PI * motion_.segment_elapsed_s() / options_.gait_period_s);
    renderer_->Render(motion_.X_WO(), *q, sim::SplitMix64(options_.seed * 100003 + index_), out);
    ++index_;
  }

 private:
  static sim::ObjectMotionOptions MotionOptions(const SimSequenceOptions& o) {
    sim::ObjectMotionOptions m = o.motion;
    m.seed = o.seed;
    return m;
  }
  static Eigen::Isometry3d Start(const sim::HandModel& hand) {
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    // Turned a little so that more than one face is in view.
    X_WO.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    X_WO.translation() = hand.ObjectCenter_W();
    return X_WO;
  }

  SimSequenceOptions options_;
  mesh::ObjectModel object_;
  sim::HandModel hand_;
  sim::ObjectMotion motion_;
  std::unique_ptr<camera::SimRenderer> renderer_;
  int frames_ = 0;
  int index_ = 0;
  int segment_ = 0;
};

// Per-frame errors of estimated poses against the truth, after the first-frame alignment
// (DESIGN.md §7): the estimate predicted from the truth is X_CO_true(t) X_CO_true(0)^-1
// X_CO_est(0); the rotation error is the angle between it and X_CO_est(t), the translation
// error the distance between their origins (O's origin: the object's visible centroid).
struct PoseErrors {
  std::vector<double> rot_deg, trans_mm;
  // With a symmetry axis (set_symmetry_axis; the object's own frame, e.g. the cylinder's z):
  // the rotation error less any turn about that axis (the swing: the angle between the axis
  // and its image under the error rotation; 0 for a pure turn about it), and the angle between
  // the error rotation's axis and the symmetry axis (0: the error is all a turn about it).
  std::vector<double> rot_sym_deg, axis_angle_deg;
  void set_symmetry_axis(const Eigen::Vector3d& a) { symmetry_axis = a.normalized(); }
  void Add(const Eigen::Isometry3d& X_true0, const Eigen::Isometry3d& X_est0,
           const Eigen::Isometry3d& X_true, const Eigen::Isometry3d& X_est) {
    const Eigen::Isometry3d predicted = X_true * X_true0.inverse() * X_est0;
    const Eigen::Matrix3d R_err = predicted.linear().transpose() * X_est.linear();
    const Eigen::AngleAxisd aa(R_err);
    rot_deg.push_back(aa.angle() * 180 / M_PI);
    trans_mm.push_back(1e3 * (predicted.translation() - X_est.translation()).norm());
    if (symmetry_axis.squaredNorm() > 0) {
      // The error rotation acts in the tracker's frame O; the axis, given in the object's
      // frame, in O: through the first frame's alignment (O -> object = X_true0^-1 X_est0).
      const Eigen::Vector3d a_O = (X_true0.inverse() * X_est0).linear().transpose() * symmetry_axis;
      rot_sym_deg.push_back(std::acos(std::clamp(a_O.dot(R_err * a_O), -1.0, 1.0)) * 180 / M_PI);
      const double c = aa.angle() > 1e-9 ? std::abs(aa.axis().dot(a_O)) : 1.0;
      axis_angle_deg.push_back(std::acos(std::clamp(c, 0.0, 1.0)) * 180 / M_PI);
    }
  }
  Eigen::Vector3d symmetry_axis = Eigen::Vector3d::Zero();
};

// The q-quantile (nearest rank) of `v`; 0 when empty.
inline double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<size_t>(std::clamp(q, 0.0, 1.0) * (v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace aurora::tracker::simseq
