#include "services/hand/core/rotation_executor.h"

#include <cmath>
#include <stdexcept>

#include "common/config/config_loader.h"
#include "common/geometry/angles.h"

namespace aurora::hand {
namespace {

using geometry::kPi;
constexpr int kFingers = 4;
constexpr int kThumb = 3;

}  // namespace

RotationExecutor::RotationExecutor(const config::RotationExecutorOptions& options,
                                   const JointLimits& limits, const std::string& config_path)
    : options_(options), limits_(limits), policy_period_s_(1.0 / options.policy_rate_hz()) {
  for (int i = 0; i < options.home_rad_size() && i < sim::kNumJoints; ++i) {
    home_[i] = options.home_rad(i);
  }
  ClampToJointLimits(limits_, &home_);
  targets_ = home_;
  if (options.policy() == config::RotationExecutorOptions::TORCHSCRIPT) {
    config::RotationExecutorOptions resolved = options;
    if (!options.policy_file().empty()) {
      resolved.set_policy_file(config::ResolveConfigPath(config_path, options.policy_file()));
    }
    policy_ = LoadTorchScriptPolicy(resolved, config_path);
  }
}

void RotationExecutor::Start(sim::Axis axis) {
  if (axis != axis_) t_s_ = 0;
  axis_ = axis;
  since_step_s_ = 0;
  q_history_.clear();  // primed again at this step
  target_history_.clear();
  PolicyStep();
}

const sim::JointVector& RotationExecutor::Step(double dt_s, const Observation& observation) {
  observation_ = observation;
  observed_ = true;
  return Step(dt_s);
}

void RotationExecutor::Stop() { axis_ = sim::Axis::kStop; }

const sim::JointVector& RotationExecutor::Step(double dt_s) {
  if (axis_ == sim::Axis::kStop) return targets_;
  t_s_ += dt_s;
  since_step_s_ += dt_s;
  if (since_step_s_ + 1e-9 >= policy_period_s_) {
    since_step_s_ -= policy_period_s_;
    if (since_step_s_ > policy_period_s_) since_step_s_ = 0;  // a long tick: no catch-up burst
    PolicyStep();
  }
  return targets_;
}

void RotationExecutor::PolicyStep() {
  sim::JointVector q = policy_ && axis_ != sim::Axis::kStop ? LearnedStep() : RawGait(axis_, t_s_);
  targets_clamped_ += ClampToJointLimits(limits_, &q);
  targets_ = q;
  ++policy_steps_;
}

sim::JointVector RotationExecutor::LearnedStep() {
  const int h = options_.policy_history();
  const sim::JointVector q_now = observed_ ? observation_.q_rad : targets_;
  if (q_history_.empty()) {  // a segment's first step: the history is the present
    q_history_.assign(h, q_now);
    target_history_.assign(h, targets_);
  } else {
    q_history_.push_front(q_now);
    target_history_.push_front(targets_);
    q_history_.resize(h);
    target_history_.resize(h);
  }
  std::vector<float>& x = policy_observation_;
  x.clear();
  x.reserve(PolicyObservationSize(h));
  for (const auto& q : q_history_) x.insert(x.end(), q.begin(), q.end());
  for (const auto& t : target_history_) x.insert(x.end(), t.begin(), t.end());
  for (int i = 0; i < sim::kNumTactile; ++i) {
    x.push_back(observed_ && observation_.touch[i] ? 1.0f : 0.0f);
  }
  x.push_back(axis_ == sim::Axis::kNegX ? 1.0f : 0.0f);
  x.push_back(axis_ == sim::Axis::kNegY ? 1.0f : 0.0f);
  x.push_back(axis_ == sim::Axis::kPosZ ? 1.0f : 0.0f);
  const std::vector<float> a = policy_->Act(x);
  if (a.size() != static_cast<size_t>(kPolicyActionSize)) {
    throw std::runtime_error("rotation policy: " + std::to_string(a.size()) +
                             " action values, expected " + std::to_string(kPolicyActionSize));
  }
  sim::JointVector q = targets_;
  for (int j = 0; j < sim::kNumJoints; ++j) q[j] += options_.policy_action_scale_rad() * a[j];
  return q;
}

sim::JointVector RotationExecutor::GaitTargets(sim::Axis axis, double t_s) const {
  sim::JointVector q = RawGait(axis, t_s);
  ClampToJointLimits(limits_, &q);
  return q;
}

sim::JointVector RotationExecutor::RawGait(sim::Axis axis, double t_s) const {
  sim::JointVector q = home_;
  if (axis != sim::Axis::kStop) {
    const double phase = 2 * kPi * t_s / options_.gait_period_s();
    for (int f = 0; f < kFingers; ++f) {
      const double psi = phase + 0.5 * kPi * f;
      const double stroke = std::sin(psi);                // push forward, return
      const double lift = std::max(0.0, -std::cos(psi));  // up while returning
      const double sign = f == kThumb ? -1.0 : 1.0;
      double* qf = &q[4 * f];
      switch (axis) {
        case sim::Axis::kNegX:
          qf[0] += sign * options_.stroke_rad() * stroke;
          break;
        case sim::Axis::kNegY:
          qf[1] += sign * options_.stroke_rad() * stroke;
          break;
        case sim::Axis::kPosZ:
          qf[0] += sign * options_.stroke_rad() * stroke;
          qf[1] += 0.5 * options_.stroke_rad() * stroke;
          break;
        case sim::Axis::kStop:
          break;
      }
      qf[2] += options_.lift_rad() * lift;
      qf[3] += 0.5 * options_.lift_rad() * lift;
    }
  }
  return q;
}

}  // namespace aurora::hand
