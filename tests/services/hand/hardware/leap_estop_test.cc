// The e-stop's path between control ticks, on the host: the GPIO reader's trip callback
// (HandService::OnEstopTrip, here called from a thread of the test at random phases against the
// 100 Hz control tick: the gpio line itself needs a kernel with gpio-sim, see vm/) stops the
// LEAP hand at once. Measured as the emulated servos see it: the time from the trip to the
// last change of their goals (the hold going out), against the 10 ms tick (FIGURE line).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/clock/clock.h"
#include "common/testing/hand_commands.h"
#include "common/testing/service_fixture.h"
#include "services/hand/hand_service.h"
#include "tests/services/hand/hardware/dynamixel_emulator.h"
#include "tests/services/hand/joint_limits_text.h"

namespace aurora::hand {
namespace {

using aurora::hand_command_t;
using aurora::hand_state_t;

class LeapEstopTest : public aurora::testing::ServiceFixture<HandService, config::HandOptions> {
 protected:
  void Command(int64_t seq, int8_t axis) {
    Publish(channels::kHandCommand,
            aurora::testing::PlannerCommand(clock::WallClockUtime(), seq, axis, 30));
  }
};

TEST_F(LeapEstopTest, TheTripStopsTheHandBeforeTheNextTick) {
  testing::DynamixelEmulator emu;
  auto states = Capture<hand_state_t>(channels::kHandState);
  Start(
      "backend: LEAP\ncontrol_rate_hz: 100\nsegment_duration_s: 6\nclock: REAL_TIME\n"
      "watchdog_timeout_s: 30\n" +
      JointLimitsText(1.2, 1.2) + "leap { device: \"" + emu.device() +
      "\" reply_timeout_ms: 20 realtime_priority: 20 }\n"
      // Targets change every tick (policy at the control rate), so the hold always changes
      // some servo's goal and the emulator's last goal change marks it.
      "executor { policy_rate_hz: 100 gait_period_s: 0.5 stroke_rad: 0.4 }\n");
  const double period_ms = 10;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> phase_us(0, 10000);
  std::vector<double> trip_to_hold_ms, trip_to_state_ms;
  int64_t seq = 0;
  for (int trial = 0; trial < 10; ++trial) {
    Command(++seq, hand_command_t::AXIS_NEG_X);
    ASSERT_TRUE(SpinUntil([&] { return dut_->mode() == HandMode::kRotating; }, 2.0)) << trial;
    Spin(0.15 + phase_us(rng) * 1e-6);
    // The "reader thread": trips while the loop runs (it may be inside a tick).
    std::atomic<int64_t> tripped_us{0};
    std::thread reader([&] {
      std::this_thread::sleep_for(std::chrono::microseconds(phase_us(rng)));
      const int64_t t = testing::DynamixelEmulator::NowUs();
      tripped_us = t;
      dut_->OnEstopTrip(t);
    });
    ASSERT_TRUE(SpinUntil(
        [&] { return !states->empty() && states->back().mode == hand_state_t::MODE_ESTOP; }, 2.0));
    reader.join();
    trip_to_state_ms.push_back((testing::DynamixelEmulator::NowUs() - tripped_us) * 1e-3);
    Spin(0.1);  // the servos' goals must not change any more
    trip_to_hold_ms.push_back((emu.LastGoalChangeUs() - tripped_us) * 1e-3);
    EXPECT_GE(emu.LastGoalChangeUs(), tripped_us.load());  // the hold did change the goals
    EXPECT_EQ(dut_->mode(), HandMode::kEstop);
    EXPECT_FALSE(dut_->backend().reading().rotating);
    const int64_t frozen = emu.LastGoalChangeUs();
    Spin(0.05);
    EXPECT_EQ(emu.LastGoalChangeUs(), frozen) << "the hand moved after the e-stop";
    dut_->ReleaseEstop();                       // (the line released)
    Command(++seq, hand_command_t::AXIS_STOP);  // re-armed
    ASSERT_TRUE(SpinUntil([&] { return dut_->mode() == HandMode::kIdle; }, 2.0));
  }
  std::sort(trip_to_hold_ms.begin(), trip_to_hold_ms.end());
  std::sort(trip_to_state_ms.begin(), trip_to_state_ms.end());
  std::printf(
      "FIGURE estop_host_trip_to_servo_hold_ms median=%.2f max=%.2f; trip_to_published_state_ms "
      "median=%.2f max=%.2f; control tick %.0f ms; trials=%zu\n",
      trip_to_hold_ms[trip_to_hold_ms.size() / 2], trip_to_hold_ms.back(),
      trip_to_state_ms[trip_to_state_ms.size() / 2], trip_to_state_ms.back(), period_ms,
      trip_to_hold_ms.size());
  // At once, not at the next tick (the old poll: up to a whole tick plus the tick's own work).
  // A tick in progress finishes first: its serial transaction cannot be cut (a half-duplex bus)
  // and lasts at most its answer window (20 ms here, 8 ms shipped), so that bounds the max.
  EXPECT_LE(trip_to_hold_ms[trip_to_hold_ms.size() / 2], 1.0);
  EXPECT_LE(trip_to_hold_ms.back(), period_ms + 20);
}

}  // namespace
}  // namespace aurora::hand
