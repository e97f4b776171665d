#include "services/hand/core/allegro_hand_backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "common/clock/clock.h"
#include "common/config/config_loader.h"

namespace aurora::hand {
namespace {

namespace ag = allegro;

std::string FingerWho(int f) {
  return std::string("finger ") + std::to_string(f) + " (" + ag::FingerName(f) + ", joints " +
         std::to_string(4 * f) + "-" + std::to_string(4 * f + 3) + ")";
}

}  // namespace

AllegroHandBackend::AllegroHandBackend(const config::HandOptions& options,
                                       const std::string& config_path)
    : options_(options.allegro()),
      limits_(JointLimitsOf(options, config_path)),
      segments_(options.executor(), limits_, config_path) {
  if (!options.has_allegro()) {
    throw config::ConfigError(config_path + ": backend ALLEGRO needs the 'allegro' section");
  }
  if (!limits_.enabled) {
    throw config::ConfigError(config_path +
                              ": backend ALLEGRO needs joint limits (fields 'joint_min_rad' and "
                              "'joint_max_rad', 16 each): the host closes the position loop");
  }
  if (options_.silence_timeout_ms() < 2 * options_.position_period_ms()) {
    throw config::ConfigError(config_path + ": field 'allegro.silence_timeout_ms' (" +
                              std::to_string(options_.silence_timeout_ms()) +
                              " ms) must be at least two position periods (position_period_ms " +
                              std::to_string(options_.position_period_ms()) + " ms)");
  }
  can_ = std::make_unique<CanSocket>(options_.interface());
  reading_.reading_fresh = false;
  StartUp();
}

AllegroHandBackend::~AllegroHandBackend() {
  if (can_ && !off_sent_) SendOff();
}

std::string AllegroHandBackend::Where() const {
  return "Allegro hand on " + options_.interface() + " (hand id " +
         std::to_string(options_.hand_id()) + ")";
}

void AllegroHandBackend::SendOff() {
  const int id = options_.hand_id();
  for (int f = 0; f < ag::kFingers; ++f) can_->Send(ag::SetTorque(id, f, {0, 0, 0, 0}, 0));
  can_->Send(ag::SystemOff(id));
  off_sent_ = true;
}

void AllegroHandBackend::StartUp() {
  const int id = options_.hand_id();
  if (!can_->Send(ag::SystemOff(id)) ||
      !can_->Send(ag::SetPeriod(id, options_.position_period_ms())) ||
      !can_->Send(ag::SystemOn(id))) {
    throw HardwareError(Where() + ": cannot send the start-up frames (" + can_->last_send_error() +
                        "); the hand was not started");
  }
  const int64_t start_us = clock::MonotonicUs();
  const int64_t deadline_us = start_us + static_cast<int64_t>(options_.start_timeout_ms() * 1000);
  std::array<bool, ag::kFingers> seen{};
  std::string errors;
  for (int64_t now = start_us; now < deadline_us; now = clock::MonotonicUs()) {
    const CanReceived r = can_->Receive(deadline_us - now);
    if (r.kind == CanReceived::kError) {
      errors = r.error;
      continue;
    }
    if (r.kind != CanReceived::kData) continue;
    const auto pose = ag::DecodeFingerPose(r.frame, id);
    if (!pose) continue;
    seen[pose->finger] = true;
    last_pose_us_[pose->finger] = clock::MonotonicUs();
    for (int k = 0; k < 4; ++k)
      reading_.joint_position_rad[4 * pose->finger + k] = pose->joint_rad[k];
    if (std::all_of(seen.begin(), seen.end(), [](bool s) { return s; })) break;
  }
  std::string silent;
  for (int f = 0; f < ag::kFingers; ++f) {
    if (!seen[f]) silent += (silent.empty() ? "" : ", ") + FingerWho(f);
  }
  if (!silent.empty()) {
    can_->Send(ag::SystemOff(id));
    off_sent_ = true;
    throw HardwareError(Where() + ": no position from " + silent + " within " +
                        std::to_string(static_cast<int>(options_.start_timeout_ms())) +
                        " ms of SYSTEM_ON" + (errors.empty() ? "" : " (last: " + errors + ")") +
                        " — check the power, the bitrate (1 Mbit/s) and hand_id; the hand was "
                        "not started");
  }
  sim::JointVector hold = reading_.joint_position_rad;
  ClampToJointLimits(limits_, &hold);
  segments_.Hold(hold);
  reading_.joint_target_rad = hold;
  reading_.reading_fresh = true;
}

void AllegroHandBackend::StartSegment(sim::Axis axis, double duration_s) {
  if (!reading_.fault.empty()) return;
  segments_.Start(axis, duration_s, &reading_);
}

void AllegroHandBackend::Stop() { segments_.Stop(&reading_); }

void AllegroHandBackend::StopNow() {
  Stop();
  if (!reading_.fault.empty()) return;  // a faulted hand already holds (or is off)
  const sim::JointVector hold = segments_.Targets(0, reading_);
  try {
    SendTorques(hold);
  } catch (const HardwareError& e) {
    Fault(e.what());
  }
}

void AllegroHandBackend::Fault(const std::string& why) {
  reading_.hardware_status = why;
  if (!reading_.fault.empty()) return;
  reading_.fault = why;
  Stop();
  SendOff();
  pwm_.fill(0);
}

void AllegroHandBackend::Drain(int64_t now_us) {
  const int id = options_.hand_id();
  std::array<bool, ag::kFingers> fresh{};
  // At most a few hundred frames per tick: a flood cannot hold the loop.
  for (int n = 0; n < 512; ++n) {
    const CanReceived r = can_->Receive(0);
    if (r.kind == CanReceived::kNone) break;
    if (r.kind == CanReceived::kError) {
      ++error_frames_;
      error_this_tick_ = true;
      reading_.hardware_status = Where() + ": " + r.error;
      if (r.bus_off)
        Fault(Where() + ": the CAN controller went bus-off (" + r.error + "); the hand is stopped");
      continue;
    }
    const auto pose = ag::DecodeFingerPose(r.frame, id);
    if (!pose) continue;
    ++pose_frames_;
    const int f = pose->finger;
    const double dt_s = (now_us - last_pose_us_[f]) * 1e-6;
    for (int k = 0; k < 4; ++k) {
      const int j = 4 * f + k;
      if (dt_s > 0 && last_pose_us_[f] != 0) {
        // First-order filter of the finite difference (positions arrive every ~3 ms).
        const double v = (pose->joint_rad[k] - reading_.joint_position_rad[j]) / dt_s;
        reading_.joint_velocity_rad_s[j] += 0.3 * (v - reading_.joint_velocity_rad_s[j]);
      }
      reading_.joint_position_rad[j] = pose->joint_rad[k];
    }
    last_pose_us_[f] = now_us;
    fresh[f] = true;
  }
  int fresh_fingers = 0;
  std::string silent;
  for (int f = 0; f < ag::kFingers; ++f) {
    if (fresh[f]) {
      ++fresh_fingers;
      continue;
    }
    ++reading_.reads_stale;
    const double age_ms = (now_us - last_pose_us_[f]) * 1e-3;
    if (age_ms > options_.silence_timeout_ms()) {
      char ms[32];
      std::snprintf(ms, sizeof ms, "%.1f", age_ms);
      Fault(Where() + ": " + FingerWho(f) + " sent no position for " + ms +
            " ms (silence_timeout_ms " +
            std::to_string(static_cast<int>(options_.silence_timeout_ms())) +
            "); the hand is stopped");
    }
  }
  reading_.reading_fresh = fresh_fingers == ag::kFingers;
  if (!reading_.reading_fresh) ++reading_.reads_failed;
}

void AllegroHandBackend::Step(double dt_s) {
  ++ticks_;
  reading_.segment_done = false;
  error_this_tick_ = false;
  segments_.Advance(dt_s, &reading_);
  Drain(clock::MonotonicUs());
  error_ticks_in_a_row_ = error_this_tick_ ? error_ticks_in_a_row_ + 1 : 0;
  if (error_ticks_in_a_row_ >= options_.max_error_ticks()) {
    Fault(Where() + ": error frames in " + std::to_string(error_ticks_in_a_row_) +
          " control ticks in a row (last: " + reading_.hardware_status + "); the hand is stopped");
  }
  if (!reading_.fault.empty()) return;  // zero torque and SYSTEM_OFF went out with the fault
  const sim::JointVector targets = segments_.Targets(dt_s, reading_);
  SendTorques(targets);
}

void AllegroHandBackend::SendTorques(const sim::JointVector& targets_rad) {
  const double max_pwm = options_.max_torque_nm() * options_.pwm_per_nm();
  for (int f = 0; f < ag::kFingers; ++f) {
    std::array<double, 4> pwm{};
    for (int k = 0; k < 4; ++k) {
      const int j = 4 * f + k;
      const double tau_nm =
          options_.p_gain_nm_per_rad() * (targets_rad[j] - reading_.joint_position_rad[j]) -
          options_.d_gain_nm_s_per_rad() * reading_.joint_velocity_rad_s[j];
      pwm[k] = std::clamp(tau_nm * options_.pwm_per_nm(), -max_pwm, max_pwm);
      pwm_[j] = pwm[k];
      reading_.joint_current_a[j] = 0;  // the v4 stream carries no current
    }
    if (!can_->Send(ag::SetTorque(options_.hand_id(), f, pwm, max_pwm))) {
      Fault(Where() + ": cannot send the torque of " + FingerWho(f) + " (" +
            can_->last_send_error() + "); the hand is stopped");
      return;
    }
  }
  reading_.joint_target_rad = targets_rad;
}

}  // namespace aurora::hand
