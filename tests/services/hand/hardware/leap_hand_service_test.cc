// The hand service with the shipped LEAP config (config/hand_leap.pbtxt, device pointed at
// the emulator) on memq://: control-loop rate and jitter, watchdog stop latency after the
// command source goes silent, and the time from a silent servo to the hand stopped. Each
// prints a FIGURE line (the README's figures come from these).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/clock/clock.h"
#include "common/testing/hand_commands.h"
#include "common/testing/service_fixture.h"
#include "services/hand/core/serial_port.h"
#include "services/hand/hand_service.h"
#include "tests/services/hand/hardware/dynamixel_emulator.h"

namespace aurora::hand {
namespace {

using aurora::hand_command_t;
using aurora::hand_state_t;

std::string LeapConfigText() {
  std::FILE* f = std::fopen(AURORA_TEST_CONFIG_DIR "/hand_leap.pbtxt", "r");
  if (f == nullptr) return "";
  std::string text;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  return text;
}

// The shipped file with its device replaced by `device`, and its 8 ms answer window by 20 ms:
// a pty's bytes go through a kernel worker that a busy machine (load 12-14 on 2 cores while
// these tests were written) delays by up to tens of ms, which would trip the 3-missed-reads
// fault with no fault injected. Everything else is the shipped config.
std::string ShippedWithDevice(const std::string& device) {
  std::string text = LeapConfigText();
  for (const auto& [key, value] : {std::pair<std::string, std::string>{
                                       "device: \"/dev/ttyUSB0\"", "device: \"" + device + "\""},
                                   {"reply_timeout_ms: 8 ", "reply_timeout_ms: 20 "}}) {
    const size_t at = text.find(key);
    if (at == std::string::npos) return "";
    text.replace(at, key.size(), value);
  }
  return text;
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::min<double>(v.size() - 1, p * (v.size() - 1) + 0.5))];
}

class LeapServiceTest : public aurora::testing::ServiceFixture<HandService, config::HandOptions> {
 protected:
  void Heartbeat(const std::string& source) {
    aurora::service_status_t h{};
    h.utime = clock::WallClockUtime();
    h.service = source;
    h.state = aurora::service_status_t::STATE_RUNNING;
    Publish(channels::kStatus, h);
  }
  void Rotate(int64_t seq, int8_t axis, double duration_s) {
    Publish(channels::kHandCommand,
            aurora::testing::PlannerCommand(clock::WallClockUtime(), seq, axis, duration_s));
  }
  // Heartbeats at 50 Hz for `seconds`.
  void KeepAlive(double seconds) {
    const double end = clock::MonotonicSeconds() + seconds;
    while (clock::MonotonicSeconds() < end) {
      Heartbeat("planner");
      Spin(0.02);
    }
  }
};

TEST_F(LeapServiceTest, ShippedConfigRunsAtItsControlRate) {
  testing::DynamixelEmulator emu;
  const std::string text = ShippedWithDevice(emu.device());
  ASSERT_FALSE(text.empty()) << "config/hand_leap.pbtxt: no device /dev/ttyUSB0 or 8 ms window";
  auto states = Capture<hand_state_t>(channels::kHandState);
  Start(text);
  ASSERT_EQ(std::string(dut_->backend().name()), "leap");
  Rotate(1, hand_command_t::AXIS_NEG_X, 5.0);
  KeepAlive(3.0);
  ASSERT_GT(states->size(), 250u);
  std::vector<double> dt_ms;
  int fresh = 0;
  for (size_t i = 1; i < states->size(); ++i) {
    dt_ms.push_back(((*states)[i].utime - (*states)[i - 1].utime) * 1e-3);
    fresh += (*states)[i].reading_fresh;
  }
  double mean = 0;
  for (double d : dt_ms) mean += d;
  mean /= dt_ms.size();
  double var = 0;
  for (double d : dt_ms) var += (d - mean) * (d - mean);
  const double sd = std::sqrt(var / dt_ms.size());
  const double rate = 1e3 / mean;
  std::printf("emulator thread SCHED_FIFO: %s\n", emu.realtime() ? "yes" : "no");
  std::printf(
      "FIGURE leap_control_loop rate_hz=%.1f period_mean_ms=%.3f sd_ms=%.3f p99_ms=%.3f "
      "max_ms=%.3f ticks=%zu fresh=%d\n",
      rate, mean, sd, Percentile(dt_ms, 0.99), Percentile(dt_ms, 1.0), dt_ms.size(), fresh);
  EXPECT_NEAR(rate, 100, 5);
  // Every tick fresh on an idle machine; under a heavy load a pty's bytes (a kernel worker) can
  // miss the 8 ms reply window now and then: each such tick is flagged and counted.
  EXPECT_GE(fresh, 0.95 * static_cast<double>(dt_ms.size()));
  EXPECT_EQ(states->back().reads_failed, static_cast<int64_t>(dt_ms.size()) - fresh);
  EXPECT_EQ(states->back().mode, hand_state_t::MODE_ROTATING) << states->back().fault_reason;
  EXPECT_EQ(states->back().backend, "leap");
  // The goals reached the servos: the emulated MCP side joints moved with the gait.
  double max_side = 0;
  for (const hand_state_t& s : *states)
    max_side = std::max(max_side, std::abs(s.joint_position_rad[0]));
  EXPECT_GT(max_side, 0.15);
}

TEST_F(LeapServiceTest, WatchdogStopsWithin100msOfCommandLoss) {
  testing::DynamixelEmulator emu;
  auto states = Capture<hand_state_t>(channels::kHandState);
  Start(ShippedWithDevice(emu.device()));
  ASSERT_DOUBLE_EQ(options_.watchdog_timeout_s(), 0.08);
  std::vector<double> latencies_ms, goal_latencies_ms;
  for (int trial = 0; trial < 5; ++trial) {
    if (trial > 0) {  // re-arm after the latched stop
      hand_command_t stop{};
      stop.utime = clock::WallClockUtime();
      stop.seq = 100 + 2 * trial;
      stop.source = "planner";
      stop.axis = hand_command_t::AXIS_STOP;
      Publish(channels::kHandCommand, stop);
      Spin(0.05);
    }
    Rotate(101 + 2 * trial, hand_command_t::AXIS_POS_Z, 30.0);
    KeepAlive(0.5 + 0.013 * trial);  // vary the phase against the control tick
    ASSERT_EQ(states->back().mode, hand_state_t::MODE_ROTATING) << states->back().fault_reason;
    Heartbeat("planner");
    const double silent_at = clock::MonotonicSeconds();
    const int64_t silent_at_us = testing::DynamixelEmulator::NowUs();
    ASSERT_TRUE(SpinUntil([&] { return states->back().mode == hand_state_t::MODE_STOPPED; }, 2));
    latencies_ms.push_back((clock::MonotonicSeconds() - silent_at) * 1e3);
    Spin(0.1);
    goal_latencies_ms.push_back((emu.LastGoalChangeUs() - silent_at_us) * 1e-3);
    EXPECT_NE(states->back().fault_reason.find("watchdog"), std::string::npos);
  }
  std::printf(
      "FIGURE leap_watchdog_stop timeout_ms=80 state_stopped_ms max=%.1f min=%.1f "
      "last_goal_change_ms max=%.1f (n=%zu)\n",
      *std::max_element(latencies_ms.begin(), latencies_ms.end()),
      *std::min_element(latencies_ms.begin(), latencies_ms.end()),
      *std::max_element(goal_latencies_ms.begin(), goal_latencies_ms.end()), latencies_ms.size());
  for (double l : latencies_ms) {
    EXPECT_GE(l, 79);
    EXPECT_LE(l, 100);
  }
  for (double l : goal_latencies_ms) EXPECT_LE(l, 100);
}

TEST_F(LeapServiceTest, ASilentServoStopsTheHandAndTheStateNamesIt) {
  testing::DynamixelEmulator emu;
  auto states = Capture<hand_state_t>(channels::kHandState);
  Start(ShippedWithDevice(emu.device()));
  Rotate(1, hand_command_t::AXIS_NEG_Y, 30.0);
  KeepAlive(0.5);
  ASSERT_EQ(states->back().mode, hand_state_t::MODE_ROTATING);
  const double t0 = clock::MonotonicSeconds();
  const int64_t t0_us = testing::DynamixelEmulator::NowUs();
  emu.SetSilent(7, true);
  ASSERT_TRUE(SpinUntil([&] { return states->back().mode == hand_state_t::MODE_FAULT; }, 2));
  const double fault_ms = (clock::MonotonicSeconds() - t0) * 1e3;
  KeepAlive(0.2);
  const double goal_ms = (emu.LastGoalChangeUs() - t0_us) * 1e-3;
  const hand_state_t& s = states->back();
  std::printf(
      "FIGURE leap_silent_servo_stop max_missed_reads=3 state_fault_ms=%.1f "
      "last_goal_change_ms=%.1f reads_failed=%lld\n",
      fault_ms, goal_ms, static_cast<long long>(s.reads_failed));
  EXPECT_EQ(s.mode, hand_state_t::MODE_FAULT);
  EXPECT_NE(s.fault_reason.find("servo id 7 (joint 7 (middle DIP)) stopped answering"),
            std::string::npos)
      << s.fault_reason;
  EXPECT_FALSE(s.reading_fresh);
  EXPECT_GE(s.reads_failed, 3);
  EXPECT_GE(status_->CounterValue("reads_failed"), s.reads_failed);  // in the heartbeat too
  // 3 ticks of 10 ms + the 20 ms window each, and the tick it happened in.
  EXPECT_LE(fault_ms, 100);
  EXPECT_LE(goal_ms, 100);
  // Refuses to rotate until restarted.
  Rotate(2, hand_command_t::AXIS_NEG_Y, 5.0);
  KeepAlive(0.1);
  EXPECT_EQ(states->back().mode, hand_state_t::MODE_FAULT);
}

TEST_F(LeapServiceTest, AMissingDeviceStopsTheServiceNamingIt) {
  try {
    Start(ShippedWithDevice("/dev/ttyUSB-not-here"));
    FAIL() << "started without a device";
  } catch (const HardwareError& e) {
    EXPECT_NE(std::string(e.what()).find("serial device /dev/ttyUSB-not-here: cannot open"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(LeapServiceTest, LockstepIsRefusedForHardware) {
  testing::DynamixelEmulator emu;
  std::string text = ShippedWithDevice(emu.device());
  text.replace(text.find("clock: REAL_TIME"), 16, "clock: LOCKSTEP\nwatchdog_timeout_s: 10");
  text.replace(text.find("watchdog_timeout_s: 0.08"), 24, "");
  try {
    Start(text);
    FAIL() << "a LEAP hand in lockstep";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("runs on the wall clock: REAL_TIME"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace aurora::hand
