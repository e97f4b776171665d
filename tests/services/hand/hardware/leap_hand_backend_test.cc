// The LEAP backend against 16 emulated XC330 servos on a pseudo-terminal: start-up as
// LEAP_Hand_API's Python path, the control tick, and each fault -> its stated behaviour.
#include "services/hand/core/leap_hand_backend.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>

#include "common/config/config_loader.h"
#include "tests/services/hand/hardware/dynamixel_emulator.h"
#include "tests/services/hand/hardware/leap_error_of.h"
#include "tests/services/hand/joint_limits_text.h"

namespace aurora::hand {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace xc = dynamixel::xc330;

// 16 limits: +-1.2 rad everywhere but the MCP side joints (+-0.4).
// The answer window of these tests: a pty's bytes go through a kernel worker that a busy
// machine (load 12 on 2 cores here) can delay by several ms; the timing tests set their own.
std::string g_reply_timeout_ms = "20";

config::HandOptions Options(const std::string& device, const std::string& extra_leap = "",
                            const std::string& executor = "gait_period_s: 1.0") {
  config::HandOptions o;
  config::ParseConfigText(
      "backend: LEAP\ncontrol_rate_hz: 100\nsegment_duration_s: 6\n"
      "clock: REAL_TIME\n" +
          JointLimitsText(0.4, 1.2) + "leap { device: \"" + device + "\" " + extra_leap +
          " realtime_priority: 20 reply_timeout_ms: " + g_reply_timeout_ms + " }\nexecutor { " +
          executor + " }\n",
      "hand_leap_test.pbtxt", &o);
  return o;
}

// Steps the backend at `rate_hz` on the wall clock for `seconds`.
void RunTicks(LeapHandBackend* b, double seconds, double rate_hz = 100) {
  const auto period = std::chrono::microseconds(static_cast<int64_t>(1e6 / rate_hz));
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; i < static_cast<int>(seconds * rate_hz); ++i) {
    b->Step(1.0 / rate_hz);
    next += period;
    std::this_thread::sleep_until(next);
  }
}

TEST(LeapAngleTest, LeapIsAllegroPlusPi) {
  EXPECT_EQ(AllegroRadToLeapTicks(0), 2048);
  EXPECT_EQ(AllegroRadToLeapTicks(-M_PI), 0);
  EXPECT_EQ(AllegroRadToLeapTicks(M_PI / 2), 3072);
  EXPECT_NEAR(LeapTicksToAllegroRad(1024), -M_PI / 2, 1e-12);
  EXPECT_EQ(JointName(13), "joint 13 (thumb MCP forward)");
}

TEST(LeapBackendTest, StartsUpAsTheLeapApiAndDoesNotMove) {
  testing::DynamixelEmulator::Options eo;
  eo.initial_position_ticks = 2100;  // not the home pose: the hand must stay here
  testing::DynamixelEmulator emu(eo);
  LeapHandBackend b(Options(emu.device()), "hand_leap_test.pbtxt");
  for (int id = 0; id < 16; ++id) {
    SCOPED_TRACE(id);
    EXPECT_EQ(emu.Value(id, xc::kOperatingMode, 1), 5u);
    EXPECT_EQ(emu.Value(id, xc::kReturnDelayTime, 1), 0u);
    // Written after the mode (a mode write resets them in the emulator, as in the firmware).
    EXPECT_EQ(emu.Value(id, xc::kPositionPGain, 2), 600u);
    EXPECT_EQ(emu.Value(id, xc::kPositionIGain, 2), 0u);
    EXPECT_EQ(emu.Value(id, xc::kPositionDGain, 2), 200u);
    EXPECT_EQ(emu.Value(id, xc::kGoalCurrent, 2), 350u);
    EXPECT_TRUE(emu.TorqueOn(id));
    EXPECT_EQ(emu.GoalTicks(id), 2100);
  }
  // Mode before gains before torque, per servo.
  const std::vector<std::string> log = emu.WriteLog();
  auto at = [&log](const std::string& s) {
    return std::find(log.begin(), log.end(), s) - log.begin();
  };
  EXPECT_LT(at("3:11"), at("3:84"));
  EXPECT_LT(at("3:84"), at("3:116"));
  EXPECT_LT(at("3:116"), std::find(log.rbegin(), log.rend(), "3:64").base() - log.begin() - 1);
  EXPECT_TRUE(b.reading().reading_fresh);
  EXPECT_NEAR(b.reading().joint_position_rad[0], LeapTicksToAllegroRad(2100), 1e-9);
  // Holding: a second of ticks leaves every servo where it was.
  RunTicks(&b, 0.3);
  for (int id = 0; id < 16; ++id) EXPECT_EQ(emu.PresentTicks(id), 2100);
  EXPECT_EQ(b.reading().reads_failed, 0);
  EXPECT_EQ(b.reading().fault, "");
}

TEST(LeapBackendTest, RotationFollowsTheGaitWithinTheJointLimits) {
  testing::DynamixelEmulator emu;
  LeapHandBackend b(Options(emu.device()), "hand_leap_test.pbtxt");
  b.StartSegment(sim::Axis::kNegX, 1.0);
  double max_side = 0, max_err = 0, max_speed = 0;
  int fresh = 0, ticks = 0;
  const auto period = std::chrono::milliseconds(10);
  auto next = std::chrono::steady_clock::now();
  while (!b.reading().segment_done && ticks < 200) {
    b.Step(0.01);
    ++ticks;
    const HandReading& r = b.reading();
    fresh += r.reading_fresh;
    for (int j = 0; j < 16; ++j) {
      // Every goal within the limits (MCP side +-0.4, others +-1.2).
      EXPECT_LE(std::abs(r.joint_target_rad[j]), (j % 4 == 0 ? 0.4 : 1.2) + 1e-9);
      if (j % 4 == 0) max_side = std::max(max_side, std::abs(r.joint_target_rad[j]));
      max_speed = std::max(max_speed, std::abs(r.joint_velocity_rad_s[j]));
    }
    if (ticks > 20) {
      for (int j = 0; j < 16; ++j) {
        max_err = std::max(max_err, std::abs(r.joint_position_rad[j] - r.joint_target_rad[j]));
      }
    }
    next += period;
    std::this_thread::sleep_until(next);
  }
  EXPECT_TRUE(b.reading().segment_done);
  EXPECT_EQ(ticks, 100);
  // Every tick fresh on an idle machine; under a heavy load a pty's bytes can miss the 4 ms
  // window now and then: such a tick is flagged and counted.
  EXPECT_GE(fresh, ticks - 2);
  EXPECT_EQ(b.reading().reads_failed, ticks - fresh);
  EXPECT_GT(max_side, 0.2);  // the gait moved the fingers (stroke 0.25 rad)
  EXPECT_LT(max_err, 0.1);   // the emulated servos followed the goals (one tick behind)
  EXPECT_GT(max_speed, 0.1);
  EXPECT_GT(b.executor().policy_steps(), 15);  // 20 Hz for 1 s
  EXPECT_LT(b.executor().policy_steps(), 25);
}

TEST(LeapBackendTest, TargetsOutsideTheLimitsAreClamped) {
  testing::DynamixelEmulator emu;
  // A stroke of 1.0 rad on the MCP side joints (limit 0.4): clamped, counted.
  LeapHandBackend b(Options(emu.device(), "", "stroke_rad: 1.0"), "x.pbtxt");
  b.StartSegment(sim::Axis::kNegX, 0.6);
  RunTicks(&b, 0.6);
  EXPECT_GT(b.executor().targets_clamped(), 0);
  for (int id = 0; id < 16; id += 4) {
    EXPECT_LE(std::abs(LeapTicksToAllegroRad(emu.GoalTicks(id))), 0.4 + 2e-3);
  }
}

TEST(LeapBackendTest, ASilentServoIsReportedThenStopsTheHandNamingIt) {
  testing::DynamixelEmulator emu;
  LeapHandBackend b(Options(emu.device(), "max_missed_reads: 3"), "x.pbtxt");
  b.StartSegment(sim::Axis::kNegY, 5.0);
  RunTicks(&b, 0.2);
  ASSERT_TRUE(b.reading().reading_fresh);
  const int64_t failed = b.reading().reads_failed, stale = b.reading().reads_stale;
  emu.SetSilent(9, true);
  b.Step(0.01);
  EXPECT_FALSE(b.reading().reading_fresh);
  EXPECT_EQ(b.reading().reads_failed - failed, 1);
  EXPECT_EQ(b.reading().reads_stale - stale, 1);  // one servo's reading carried over, flagged
  EXPECT_THAT(b.reading().hardware_status,
              HasSubstr("servo id 9 (joint 9 (ring MCP forward)): no answer"));
  EXPECT_EQ(b.reading().fault, "");
  b.Step(0.01);
  b.Step(0.01);
  EXPECT_THAT(b.reading().fault, HasSubstr("servo id 9"));
  EXPECT_THAT(b.reading().fault, HasSubstr("stopped answering (3 control ticks in a row)"));
  EXPECT_FALSE(b.reading().rotating);
  // Stopped: the goals hold where the servos were read last.
  const int64_t changed = emu.LastGoalChangeUs();
  RunTicks(&b, 0.2);
  EXPECT_EQ(emu.LastGoalChangeUs(), changed);
  b.StartSegment(sim::Axis::kNegY, 5.0);  // a faulted backend refuses to move
  RunTicks(&b, 0.1);
  EXPECT_EQ(emu.LastGoalChangeUs(), changed);
}

TEST(LeapBackendTest, ABadCrcIsAFailedReadNotAValue) {
  testing::DynamixelEmulator emu;
  LeapHandBackend b(Options(emu.device(), "max_missed_reads: 5"), "x.pbtxt");
  b.StartSegment(sim::Axis::kPosZ, 5.0);
  RunTicks(&b, 0.1);
  const double before = b.reading().joint_position_rad[4];
  const int64_t crc_before = b.bus().crc_errors();
  emu.SetBadCrc(4, true);
  RunTicks(&b, 0.03);
  EXPECT_EQ(b.bus().crc_errors() - crc_before, 3);
  EXPECT_FALSE(b.reading().reading_fresh);
  EXPECT_EQ(b.reading().reads_failed, 3);
  EXPECT_EQ(b.reading().joint_position_rad[4], before);  // carried over, and flagged
  EXPECT_THAT(b.reading().hardware_status, HasSubstr("servo id 4"));
  emu.SetBadCrc(4, false);
  RunTicks(&b, 0.03);
  EXPECT_TRUE(b.reading().reading_fresh);
  EXPECT_EQ(b.reading().fault, "");
}

TEST(LeapBackendTest, AHardwareAlertSurfacesAndStopsTheHand) {
  testing::DynamixelEmulator emu;
  LeapHandBackend b(Options(emu.device()), "x.pbtxt");
  b.StartSegment(sim::Axis::kNegX, 5.0);
  RunTicks(&b, 0.1);
  emu.SetError(12, dynamixel::kErrorAlertBit, 0x20);  // overload
  b.Step(0.01);
  EXPECT_EQ(b.reading().servo_error[12], dynamixel::kErrorAlertBit);
  EXPECT_EQ(b.reading().servo_hardware_error[12], 0x20);
  EXPECT_THAT(
      b.reading().fault,
      HasSubstr("servo id 12 (joint 12 (thumb MCP side)) raised a hardware alert: overload"));
  EXPECT_FALSE(b.reading().rotating);
}

TEST(LeapBackendTest, AResultErrorIsReportedPerServo) {
  testing::DynamixelEmulator emu;
  LeapHandBackend b(Options(emu.device(), "max_missed_reads: 100"), "x.pbtxt");
  emu.SetError(2, dynamixel::kResultFail);
  RunTicks(&b, 0.05);
  EXPECT_EQ(b.reading().servo_error[2], dynamixel::kResultFail);
  EXPECT_FALSE(b.reading().reading_fresh);
  EXPECT_THAT(b.reading().hardware_status,
              HasSubstr("servo id 2 (joint 2 (index PIP)): result fail"));
  EXPECT_EQ(b.reading().fault, "");
}

TEST(LeapBackendTest, ALateAnswerIsAMissedReadAndOnTimeIsFine) {
  testing::DynamixelEmulator emu;
  g_reply_timeout_ms = "10";
  LeapHandBackend b(Options(emu.device(), "max_missed_reads: 100"), "x.pbtxt");
  g_reply_timeout_ms = "20";
  emu.SetLateUs(6, 2000);  // within the 10 ms window
  RunTicks(&b, 0.5, 20);
  EXPECT_LE(b.reading().reads_failed, 1);  // (a load spike may add 8 ms)
  const int64_t failed_before = b.reading().reads_failed;
  emu.SetLateUs(6, 30000);  // past it; arrives before the next tick's request (50 ms)
  RunTicks(&b, 0.5, 20);
  EXPECT_GE(b.reading().reads_failed - failed_before, 9);
  EXPECT_THAT(b.reading().hardware_status, HasSubstr("servo id 6"));
  EXPECT_EQ(b.bus().bad_answers(), 0);  // the late answers were discarded, never taken as new
}

TEST(LeapBackendTest, AMissingDeviceIsNamed) {
  EXPECT_THAT(LeapErrorOf(Options("/dev/does-not-exist-hand")),
              HasSubstr("serial device /dev/does-not-exist-hand: cannot open (No such file"));
}

TEST(LeapBackendTest, ANonTtyDeviceIsNamed) {
  EXPECT_THAT(LeapErrorOf(Options("/dev/null")),
              HasSubstr("serial device /dev/null: not a terminal"));
}

TEST(LeapBackendTest, ABusyDeviceIsRefused) {
  testing::DynamixelEmulator emu;
  LeapHandBackend first(Options(emu.device()), "x.pbtxt");
  EXPECT_THAT(LeapErrorOf(Options(emu.device())),
              HasSubstr("serial device " + emu.device() + ": busy"));
}

TEST(LeapBackendTest, AnUnsupportedBaudRateIsNamed) {
  testing::DynamixelEmulator emu;
  EXPECT_THAT(LeapErrorOf(Options(emu.device(), "baud_rate: 250000")),
              HasSubstr("serial device " + emu.device() +
                        ": baud rate 250000 is not a termios speed (allowed: 9600, 57600"));
  try {
    Options(emu.device(), "baud_rate: 4500000");
    ADD_FAILURE() << "4.5 Mbaud accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("field 'leap.baud_rate' = 4.5e+06 is out of range"));
  }
}

TEST(LeapBackendTest, AWrongBaudRateNamesTheIdsAndTheHandNeverMoves) {
  testing::DynamixelEmulator emu;  // servos at 4 Mbaud
  const std::string e = LeapErrorOf(Options(emu.device(), "baud_rate: 1000000 ping_attempts: 1"));
  EXPECT_THAT(e, HasSubstr("at 1000000 baud: servo ids 0 (joint 0 (index MCP side)), 1"));
  EXPECT_THAT(e, HasSubstr("set to this baud rate"));
  for (int id = 0; id < 16; ++id) {
    EXPECT_FALSE(emu.TorqueOn(id));
    EXPECT_EQ(emu.GoalWrites(id), 0);
  }
}

TEST(LeapBackendTest, AServoThatDoesNotAnswerAtStartUpIsNamedAndTheHandNeverMoves) {
  testing::DynamixelEmulator emu;
  emu.SetSilent(11, true);
  const std::string e = LeapErrorOf(Options(emu.device()));
  EXPECT_THAT(e, HasSubstr("LEAP hand on " + emu.device()));
  EXPECT_THAT(e, HasSubstr("servo id 11 (joint 11 (ring DIP)) did not answer a ping"));
  EXPECT_THAT(e, Not(HasSubstr("servo id 10")));
  EXPECT_THAT(e, HasSubstr("the hand was not started"));
  EXPECT_TRUE(emu.WriteLog().empty());
}

TEST(LeapBackendTest, AMissingIdInTheEmulatedBusIsNamed) {
  testing::DynamixelEmulator::Options eo;
  eo.ids = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 16};  // 15 is wired as 16
  testing::DynamixelEmulator emu(eo);
  EXPECT_THAT(LeapErrorOf(Options(emu.device(), "ping_attempts: 1")),
              HasSubstr("servo id 15 (joint 15 (thumb DIP)) did not answer"));
}

TEST(LeapBackendTest, BadOptionsAreNamed) {
  testing::DynamixelEmulator emu;
  EXPECT_THAT(LeapErrorOf(Options(emu.device(), "servo_ids: [1, 2, 3]")),
              HasSubstr("field 'leap.servo_ids' needs 16 ids, got 3"));
  config::HandOptions no_limits = Options(emu.device());
  no_limits.clear_joint_min_rad();
  no_limits.clear_joint_max_rad();
  EXPECT_THAT(LeapErrorOf(no_limits), HasSubstr("backend LEAP needs joint limits"));
}

}  // namespace
}  // namespace aurora::hand
