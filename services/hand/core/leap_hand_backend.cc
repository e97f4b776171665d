#include "services/hand/core/leap_hand_backend.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "common/config/config_loader.h"
#include "common/geometry/angles.h"

namespace aurora::hand {
namespace {

namespace dxl = dynamixel;
namespace xc = dynamixel::xc330;

using geometry::kPi;
constexpr int64_t kStartUpReplyTimeoutUs = 50000;

std::vector<uint8_t> U8(int v) { return {static_cast<uint8_t>(v)}; }
std::vector<uint8_t> U16(int v) {
  std::vector<uint8_t> out;
  dxl::PutU16(&out, static_cast<uint16_t>(v));
  return out;
}
std::vector<uint8_t> U32(int32_t v) {
  std::vector<uint8_t> out;
  dxl::PutU32(&out, static_cast<uint32_t>(v));
  return out;
}

std::string Byte(uint8_t b) {
  char s[8];
  std::snprintf(s, sizeof s, "0x%02X", b);
  return s;
}

}  // namespace

int32_t AllegroRadToLeapTicks(double allegro_rad) {
  return static_cast<int32_t>(std::lround((allegro_rad + kPi) * xc::kTicksPerTurn / (2 * kPi)));
}

double LeapTicksToAllegroRad(int32_t ticks) {
  return static_cast<double>(ticks) * 2 * kPi / xc::kTicksPerTurn - kPi;
}

std::string JointName(int joint) {
  static const char* kFingers[4] = {"index", "middle", "ring", "thumb"};
  static const char* kJoints[4] = {"MCP side", "MCP forward", "PIP", "DIP"};
  if (joint < 0 || joint >= sim::kNumJoints) return "joint " + std::to_string(joint);
  return "joint " + std::to_string(joint) + " (" + kFingers[joint / 4] + " " + kJoints[joint % 4] +
         ")";
}

LeapHandBackend::LeapHandBackend(const config::HandOptions& options, const std::string& config_path)
    : options_(options.leap()),
      limits_(JointLimitsOf(options, config_path)),
      segments_(options.executor(), limits_, config_path) {
  if (!options.has_leap()) {
    throw config::ConfigError(config_path + ": backend LEAP needs the 'leap' section");
  }
  if (options_.servo_ids_size() == 0) {
    for (int i = 0; i < sim::kNumJoints; ++i) ids_.push_back(static_cast<uint8_t>(i));
  } else if (options_.servo_ids_size() != sim::kNumJoints) {
    throw config::ConfigError(config_path + ": field 'leap.servo_ids' needs " +
                              std::to_string(sim::kNumJoints) + " ids, got " +
                              std::to_string(options_.servo_ids_size()));
  } else {
    for (int id : options_.servo_ids()) {
      for (uint8_t seen : ids_) {
        if (seen == id) {
          throw config::ConfigError(config_path + ": field 'leap.servo_ids': id " +
                                    std::to_string(id) + " appears twice");
        }
      }
      ids_.push_back(static_cast<uint8_t>(id));
    }
  }
  if (!limits_.enabled) {
    throw config::ConfigError(config_path +
                              ": backend LEAP needs joint limits (fields 'joint_min_rad' and "
                              "'joint_max_rad', 16 each): mode 5 ignores the servos' own limits");
  }
  if (options_.realtime_priority() > 0) {
    sched_param sp{};
    sp.sched_priority = options_.realtime_priority();
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    realtime_note_ =
        e == 0 ? "SCHED_FIFO priority " + std::to_string(sp.sched_priority)
               : std::string("SCHED_FIFO refused (") + std::strerror(e) + "): the normal scheduler";
    if (e != 0) std::fprintf(stderr, "[hand] leap: %s\n", realtime_note_.c_str());
  }
  auto port = std::make_unique<SerialPort>(options_.device(), options_.baud_rate());
  bus_ = std::make_unique<dxl::DynamixelBus>(
      std::move(port), static_cast<int64_t>(std::llround(options_.reply_timeout_ms() * 1000)));
  reading_.reading_fresh = false;
  // Start-up is not timed: a generous answer window (a busy machine can delay a pty's or a USB
  // adapter's bytes by milliseconds); the control tick then uses reply_timeout_ms.
  const int64_t tick_timeout_us = bus_->reply_timeout_us();
  bus_->set_reply_timeout_us(std::max<int64_t>(tick_timeout_us, kStartUpReplyTimeoutUs));
  StartUp();
  bus_->set_reply_timeout_us(tick_timeout_us);
}

void LeapHandBackend::WriteAll(uint16_t address, const std::vector<uint8_t>& data,
                               const std::string& what) {
  for (int j = 0; j < sim::kNumJoints; ++j) {
    dxl::Reply r;
    for (int a = 0; a < options_.ping_attempts() && !r.answered; ++a) {
      r = bus_->Write(ids_[j], address, data);
    }
    if (!r.answered || (r.error & 0x7F) != 0) {
      throw HardwareError("LEAP hand on " + options_.device() + ": servo id " +
                          std::to_string(ids_[j]) + " (" + JointName(j) + ") " +
                          (r.answered ? "refused " + what + ": " + dxl::ResultCodeName(r.error)
                                      : "did not answer the write of " + what) +
                          "; the hand was not started");
    }
  }
}

void LeapHandBackend::StartUp() {
  const std::string where =
      "LEAP hand on " + options_.device() + " at " + std::to_string(options_.baud_rate()) + " baud";
  std::vector<std::string> silent, foreign;
  for (int j = 0; j < sim::kNumJoints; ++j) {
    dxl::Reply r;
    for (int a = 0; a < options_.ping_attempts() && !r.answered; ++a) r = bus_->Ping(ids_[j]);
    if (!r.answered) {
      silent.push_back(std::to_string(ids_[j]) + " (" + JointName(j) + ")");
    } else if (r.data.size() == 3 && dxl::GetU16(r.data.data()) != xc::kModelXc330M288) {
      foreign.push_back(std::to_string(ids_[j]) + " (model " +
                        std::to_string(dxl::GetU16(r.data.data())) + ")");
    }
    if (r.answered && r.data.size() == 3) firmware_[j] = r.data[2];
  }
  if (!silent.empty()) {
    std::string list;
    for (const std::string& s : silent) list += (list.empty() ? "" : ", ") + s;
    throw HardwareError(where + ": servo id" + (silent.size() > 1 ? "s " : " ") + list +
                        " did not answer a ping (" + std::to_string(options_.ping_attempts()) +
                        " tries, " + std::to_string(bus_->reply_timeout_us() / 1000) +
                        " ms each) — check the ids, the power, the cable and that the servos "
                        "are set to this baud rate; the hand was not started");
  }
  if (!foreign.empty()) {
    std::string list;
    for (const std::string& s : foreign) list += (list.empty() ? "" : ", ") + s;
    throw HardwareError(where + ": servo id " + list + " is not an XC330-M288 (model " +
                        std::to_string(xc::kModelXc330M288) + "); the hand was not started");
  }
  // The read mode: Fast Sync Read needs firmware v46 on every servo.
  std::string old_firmware;
  for (int j = 0; j < sim::kNumJoints; ++j) {
    if (firmware_[j] < xc::kFirstFirmwareWithFastSyncRead) {
      old_firmware += (old_firmware.empty() ? "" : ", ") + std::to_string(ids_[j]) + " (" +
                      JointName(j) + ", firmware v" + std::to_string(firmware_[j]) + ")";
    }
  }
  switch (options_.read_mode()) {
    case config::LeapHandOptions::FAST_SYNC_READ:
      if (!old_firmware.empty()) {
        throw HardwareError(where + ": field 'leap.read_mode' FAST_SYNC_READ needs firmware v" +
                            std::to_string(xc::kFirstFirmwareWithFastSyncRead) +
                            " or above on every servo; servo id " + old_firmware +
                            " has not (use AUTO or SYNC_READ, or update the firmware); the hand "
                            "was not started");
      }
      fast_sync_read_ = true;
      break;
    case config::LeapHandOptions::SYNC_READ:
      fast_sync_read_ = false;
      break;
    default:  // AUTO
      fast_sync_read_ = old_firmware.empty();
      if (!fast_sync_read_) {
        read_mode_note_ = "read_mode AUTO: sync read, Fast Sync Read needs firmware v" +
                          std::to_string(xc::kFirstFirmwareWithFastSyncRead) + "; servo id " +
                          old_firmware + " has not";
        std::fprintf(stderr, "[hand] leap: %s\n", read_mode_note_.c_str());
      }
      break;
  }
  WriteAll(xc::kTorqueEnable, U8(0), "torque off");
  WriteAll(xc::kReturnDelayTime, U8(0), "return delay 0");
  WriteAll(xc::kOperatingMode, U8(xc::kModeCurrentBasedPosition), "operating mode 5");
  WriteAll(xc::kPositionPGain, U16(options_.position_p_gain()), "the P gain");
  WriteAll(xc::kPositionIGain, U16(options_.position_i_gain()), "the I gain");
  WriteAll(xc::kPositionDGain, U16(options_.position_d_gain()), "the D gain");
  WriteAll(xc::kGoalCurrent, U16(options_.current_limit_ma()), "the goal current");
  // Hold where the servos are: goal = present position, then torque on.
  for (int a = 0; a < options_.ping_attempts(); ++a) {
    missed_.fill(0);
    reading_.fault.clear();
    ReadPresent();
    if (reading_.reading_fresh) break;
  }
  if (!reading_.reading_fresh) {
    throw HardwareError(where + ": the first read of the present positions failed: " +
                        reading_.hardware_status + "; the hand was not started");
  }
  for (int j = 0; j < sim::kNumJoints; ++j) {
    dxl::Reply r;
    for (int a = 0; a < options_.ping_attempts() && !r.answered; ++a) {
      r = bus_->Write(ids_[j], xc::kGoalPosition,
                      U32(AllegroRadToLeapTicks(reading_.joint_position_rad[j])));
    }
    if (!r.ok()) {
      throw HardwareError(where + ": servo id " + std::to_string(ids_[j]) + " (" + JointName(j) +
                          ") did not take its goal position; the hand was not started");
    }
  }
  WriteAll(xc::kTorqueEnable, U8(1), "torque on");
  segments_.Hold(reading_.joint_position_rad);
  reading_.joint_target_rad = reading_.joint_position_rad;
  reading_.reads_failed = 0;
  reading_.reads_stale = 0;
  reading_.hardware_status.clear();
  missed_.fill(0);
}

void LeapHandBackend::StartSegment(sim::Axis axis, double duration_s) {
  if (!reading_.fault.empty()) return;
  segments_.Start(axis, duration_s, &reading_);
}

void LeapHandBackend::Stop() { segments_.Stop(&reading_); }

void LeapHandBackend::StopNow() {
  Stop();
  if (!reading_.fault.empty()) return;  // a faulted hand already holds (or is off)
  const sim::JointVector hold = segments_.Targets(0, reading_);
  try {
    SendGoals(hold);
  } catch (const HardwareError& e) {
    Fault(e.what());
  }
}

void LeapHandBackend::Fault(const std::string& why) {
  reading_.hardware_status = why;
  if (!reading_.fault.empty()) return;  // already holding where the first fault found it
  reading_.fault = why;
  Stop();
}

void LeapHandBackend::Step(double dt_s) {
  ++ticks_;
  reading_.segment_done = false;
  segments_.Advance(dt_s, &reading_);
  const sim::JointVector targets = segments_.Targets(dt_s, reading_);
  try {
    SendGoals(targets);
    ReadPresent();
  } catch (const HardwareError& e) {
    ++reading_.reads_failed;
    reading_.reads_stale += sim::kNumJoints;
    reading_.reading_fresh = false;
    Fault(e.what());
  }
}

void LeapHandBackend::SendGoals(const sim::JointVector& targets_rad) {
  std::vector<std::vector<uint8_t>> data(sim::kNumJoints);
  for (int j = 0; j < sim::kNumJoints; ++j) data[j] = U32(AllegroRadToLeapTicks(targets_rad[j]));
  bus_->SyncWrite(xc::kGoalPosition, 4, ids_, data);
  reading_.joint_target_rad = targets_rad;
}

void LeapHandBackend::ReadPresent() {
  const std::vector<dxl::Reply> replies =
      fast_sync_read_ ? bus_->FastSyncRead(xc::kPresentCurrent, xc::kPresentBlockLength, ids_)
                      : bus_->SyncRead(xc::kPresentCurrent, xc::kPresentBlockLength, ids_);
  std::string problems;
  int fresh = 0;
  for (int j = 0; j < sim::kNumJoints; ++j) {
    const dxl::Reply& r = replies[j];
    const std::string who = "servo id " + std::to_string(ids_[j]) + " (" + JointName(j) + ")";
    if (!r.answered) {
      ++missed_[j];
      problems += (problems.empty() ? "" : "; ") + who +
                  (fast_sync_read_ ? ": no answer in the Fast Sync Read (" : ": no answer (") +
                  std::to_string(missed_[j]) + " in a row)";
      if (missed_[j] >= options_.max_missed_reads()) {
        Fault("LEAP hand on " + options_.device() + ": " + who + " stopped answering (" +
              std::to_string(missed_[j]) + " control ticks in a row); the hand is stopped");
      }
      continue;
    }
    reading_.servo_error[j] = r.error;
    if (r.error & dxl::kErrorAlertBit) {
      const dxl::Reply hw = bus_->Read(ids_[j], xc::kHardwareErrorStatus, 1);
      const uint8_t status = hw.answered && hw.data.size() == 1 ? hw.data[0] : 0;
      reading_.servo_hardware_error[j] = status;
      Fault("LEAP hand on " + options_.device() + ": " + who + " raised a hardware alert: " +
            (hw.answered
                 ? dxl::HardwareErrorName(status) + " (Hardware Error Status " + Byte(status) + ")"
                 : std::string("Hardware Error Status unreadable")) +
            "; the servo needs a reboot; the hand is stopped");
    }
    if ((r.error & 0x7F) != 0) {
      ++missed_[j];
      problems += (problems.empty() ? "" : "; ") + who + ": " + dxl::ResultCodeName(r.error);
      continue;
    }
    missed_[j] = 0;
    const uint8_t* d = r.data.data();
    reading_.joint_current_a[j] = static_cast<int16_t>(dxl::GetU16(d)) * xc::kCurrentUnitA;
    reading_.joint_velocity_rad_s[j] =
        static_cast<int32_t>(dxl::GetU32(d + 2)) * xc::kVelocityUnitRpm * 2 * kPi / 60.0;
    reading_.joint_position_rad[j] =
        LeapTicksToAllegroRad(static_cast<int32_t>(dxl::GetU32(d + 6)));
    ++fresh;
  }
  reading_.reading_fresh = fresh == sim::kNumJoints;
  if (!reading_.reading_fresh) {
    ++reading_.reads_failed;
    reading_.reads_stale += sim::kNumJoints - fresh;
    if (reading_.fault.empty()) reading_.hardware_status = problems;
  }
}

void LeapHandBackend::ReinitServo(int j) {
  const uint8_t id = ids_[j];
  const std::string who = "servo id " + std::to_string(id) + " (" + JointName(j) + ")";
  auto write = [&](uint16_t address, const std::vector<uint8_t>& data, const std::string& what) {
    dxl::Reply r;
    for (int a = 0; a < options_.ping_attempts() && !r.answered; ++a) {
      r = bus_->Write(id, address, data);
    }
    if (!r.ok()) {
      throw HardwareError(
          who + (r.answered
                     ? " refused " + what + " after its reboot: " + dxl::ResultCodeName(r.error)
                     : " did not answer the write of " + what + " after its reboot"));
    }
  };
  write(xc::kTorqueEnable, U8(0), "torque off");
  write(xc::kReturnDelayTime, U8(0), "return delay 0");
  write(xc::kOperatingMode, U8(xc::kModeCurrentBasedPosition), "operating mode 5");
  write(xc::kPositionPGain, U16(options_.position_p_gain()), "the P gain");
  write(xc::kPositionIGain, U16(options_.position_i_gain()), "the I gain");
  write(xc::kPositionDGain, U16(options_.position_d_gain()), "the D gain");
  write(xc::kGoalCurrent, U16(options_.current_limit_ma()), "the goal current");
  dxl::Reply present;
  for (int a = 0; a < options_.ping_attempts() && !present.ok(); ++a) {
    present = bus_->Read(id, xc::kPresentPosition, 4);
  }
  if (!present.ok() || present.data.size() != 4) {
    throw HardwareError(who + " did not report its present position after its reboot");
  }
  const int32_t ticks = static_cast<int32_t>(dxl::GetU32(present.data.data()));
  write(xc::kGoalPosition, U32(ticks), "its goal position");
  write(xc::kTorqueEnable, U8(1), "torque on");
  dxl::Reply hw;
  for (int a = 0; a < options_.ping_attempts() && !hw.ok(); ++a) {
    hw = bus_->Read(id, xc::kHardwareErrorStatus, 1);
  }
  if (!hw.ok() || hw.data.size() != 1 || hw.data[0] != 0 || (hw.error & dxl::kErrorAlertBit)) {
    throw HardwareError(
        who + " still reports a hardware error after its reboot" +
        (hw.ok() && hw.data.size() == 1 ? ": " + dxl::HardwareErrorName(hw.data[0]) : ""));
  }
  reading_.joint_position_rad[j] = LeapTicksToAllegroRad(ticks);
  reading_.servo_error[j] = 0;
  reading_.servo_hardware_error[j] = 0;
  missed_[j] = 0;
}

std::string LeapHandBackend::Recover(bool holding) {
  const std::string where = "LEAP hand on " + options_.device();
  if (reading_.fault.empty()) return "";  // nothing to recover
  std::vector<int> broken;
  for (int j = 0; j < sim::kNumJoints; ++j) {
    if (reading_.servo_hardware_error[j] != 0 || (reading_.servo_error[j] & dxl::kErrorAlertBit)) {
      broken.push_back(j);
    }
  }
  if (broken.empty()) {
    return where + ": the fault (" + reading_.fault +
           ") is not a hardware-error shutdown; a REBOOT does not cure it: restart the hand "
           "service";
  }
  if (holding && !options_.recover_while_holding()) {
    return where +
           ": the object is held (a tactile channel reads contact) and a reboot turns the "
           "servos' torque off: release it first, or set leap.recover_while_holding";
  }
  const int64_t tick_timeout_us = bus_->reply_timeout_us();
  bus_->set_reply_timeout_us(std::max<int64_t>(tick_timeout_us, kStartUpReplyTimeoutUs));
  std::string failed;
  auto fail = [&failed](const std::string& why) { failed += (failed.empty() ? "" : "; ") + why; };
  for (int j : broken) {
    const std::string who = "servo id " + std::to_string(ids_[j]) + " (" + JointName(j) + ")";
    dxl::Reply r;
    for (int a = 0; a < options_.ping_attempts() && !r.answered; ++a) r = bus_->Reboot(ids_[j]);
    if (!r.answered) {
      fail(who + " did not answer its REBOOT");
      continue;
    }
  }
  // Bounded wait until each rebooted servo answers a ping again.
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::microseconds(std::llround(options_.reboot_timeout_ms() * 1000));
  bus_->set_reply_timeout_us(std::min<int64_t>(kStartUpReplyTimeoutUs, 20000));
  for (int j : broken) {
    const std::string who = "servo id " + std::to_string(ids_[j]) + " (" + JointName(j) + ")";
    if (failed.find(who) != std::string::npos) continue;
    bool back = false;
    while (!back) {
      back = bus_->Ping(ids_[j]).answered;
      if (back || std::chrono::steady_clock::now() >= deadline) break;
    }
    if (!back) {
      fail(who + " did not answer a ping within " +
           std::to_string(static_cast<int>(options_.reboot_timeout_ms())) + " ms of its REBOOT");
      continue;
    }
  }
  bus_->set_reply_timeout_us(std::max<int64_t>(tick_timeout_us, kStartUpReplyTimeoutUs));
  if (failed.empty()) {
    for (int j : broken) {
      try {
        ReinitServo(j);
      } catch (const HardwareError& e) {
        fail(e.what());
      }
    }
  }
  bus_->set_reply_timeout_us(tick_timeout_us);
  if (!failed.empty()) {
    reading_.hardware_status = where + ": recovery failed: " + failed + "; the hand stays stopped";
    return reading_.hardware_status;
  }
  // Hold where every servo is now.
  reading_.fault.clear();
  reading_.hardware_status.clear();
  missed_.fill(0);
  ReadPresent();
  if (!reading_.fault.empty() || !reading_.reading_fresh) {
    const std::string why = where + ": after the reboot the servos did not all answer: " +
                            (reading_.fault.empty() ? reading_.hardware_status : reading_.fault);
    if (reading_.fault.empty()) reading_.fault = why;
    return why;
  }
  segments_.Hold(reading_.joint_position_rad);
  reading_.joint_target_rad = reading_.joint_position_rad;
  SendGoals(reading_.joint_position_rad);
  return "";
}

}  // namespace aurora::hand
