#include "common/bus/bus.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "aurora/hand_command_t.hpp"
#include "aurora/service_status_t.hpp"
#include "common/bus/channels.h"
#include "common/bus/event_loop.h"
#include "common/bus/status_reporter.h"
#include "common/clock/clock.h"
#include "common/testing/service_fixture.h"

namespace aurora::bus {
namespace {

aurora::hand_command_t Command(int64_t seq) {
  aurora::hand_command_t c{};
  c.utime = 1000 + seq;
  c.seq = seq;
  c.source = "test";
  c.axis = aurora::hand_command_t::AXIS_POS_Z;
  c.segment_duration_s = 6.0;
  return c;
}

class BusTest : public ::testing::Test {
 protected:
  BusTest() : lcm_("memq://"), dut_(&lcm_, BusOptions{"test", 3600, 100}), loop_(&lcm_) {}
  bool SpinUntilReceived(int64_t n) {
    return loop_.RunUntil([&] { return dut_.counters().received >= n; }, 5.0);
  }
  lcm::LCM lcm_;
  Bus dut_;
  EventLoop loop_;
};

TEST_F(BusTest, TypedRoundTripOnMemq) {
  std::vector<aurora::hand_command_t> got;
  dut_.Subscribe<aurora::hand_command_t>(
      channels::kHandCommand, [&](const aurora::hand_command_t& c) { got.push_back(c); });
  ASSERT_TRUE(dut_.Publish(channels::kHandCommand, Command(3)));
  ASSERT_TRUE(SpinUntilReceived(1));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].seq, 3);
  EXPECT_EQ(got[0].source, "test");
  EXPECT_EQ(dut_.counters().handled, 1);
  EXPECT_EQ(dut_.counters().published, 1);
}

TEST_F(BusTest, TruncatedAndGarbageAreDroppedAndCountedAndTheBusGoesOn) {
  int handled = 0;
  dut_.Subscribe<aurora::hand_command_t>(channels::kHandCommand,
                                         [&](const aurora::hand_command_t&) { ++handled; });
  std::vector<uint8_t> bytes = testing::Encode(Command(1));
  // Truncated: a valid fingerprint, the body cut short.
  ASSERT_TRUE(
      dut_.PublishRaw(channels::kHandCommand, bytes.data(), static_cast<int>(bytes.size()) - 3));
  // Garbage: random bytes.
  std::vector<uint8_t> garbage(100);
  for (size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<uint8_t>(i * 37 + 11);
  ASSERT_TRUE(dut_.PublishRaw(channels::kHandCommand, garbage.data(), 100));
  // Too short to hold a fingerprint.
  ASSERT_TRUE(dut_.PublishRaw(channels::kHandCommand, garbage.data(), 3));
  // Trailing bytes after a valid message.
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  ASSERT_TRUE(
      dut_.PublishRaw(channels::kHandCommand, longer.data(), static_cast<int>(longer.size())));
  // And a good one afterwards.
  ASSERT_TRUE(dut_.Publish(channels::kHandCommand, Command(2)));
  ASSERT_TRUE(SpinUntilReceived(5));
  EXPECT_EQ(dut_.counters().decode_failures, 4);
  EXPECT_EQ(handled, 1);
  EXPECT_NE(dut_.last_error().find("trailing bytes"), std::string::npos) << dut_.last_error();
  EXPECT_NE(dut_.last_error().find(channels::kHandCommand), std::string::npos);
}

TEST_F(BusTest, WrongTypeOnAChannelIsAFingerprintMismatch) {
  int handled = 0;
  dut_.Subscribe<aurora::hand_command_t>("X", [&](const aurora::hand_command_t&) { ++handled; });
  aurora::service_status_t status{};
  status.service = "other";
  ASSERT_TRUE(dut_.Publish("X", status));
  ASSERT_TRUE(SpinUntilReceived(1));
  EXPECT_EQ(dut_.counters().decode_failures, 1);
  EXPECT_EQ(handled, 0);
  EXPECT_NE(dut_.last_error().find("fingerprint"), std::string::npos) << dut_.last_error();
}

TEST_F(BusTest, HandlerExceptionIsCaughtCountedAndReported) {
  int calls = 0;
  dut_.Subscribe<aurora::hand_command_t>(channels::kHandCommand,
                                         [&](const aurora::hand_command_t& c) {
                                           ++calls;
                                           if (c.seq == 1)
                                             throw std::runtime_error("boom in handler");
                                         });
  ASSERT_TRUE(dut_.Publish(channels::kHandCommand, Command(1)));
  ASSERT_TRUE(dut_.Publish(channels::kHandCommand, Command(2)));
  ASSERT_TRUE(SpinUntilReceived(2));
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(dut_.counters().handler_exceptions, 1);
  EXPECT_EQ(dut_.counters().handled, 1);
  EXPECT_NE(dut_.last_error().find("boom in handler"), std::string::npos);
}

TEST_F(BusTest, StatusReporterPublishesCountersAndDegradedState) {
  StatusReporter status("svc", 50.0, &dut_, &loop_);
  status.Counter("frames") = 7;
  std::vector<aurora::service_status_t> heartbeats;
  dut_.Subscribe<aurora::service_status_t>(
      channels::kStatus, [&](const aurora::service_status_t& s) { heartbeats.push_back(s); });
  ASSERT_TRUE(loop_.RunUntil([&] { return heartbeats.size() >= 2; }, 2.0));
  EXPECT_EQ(heartbeats.back().service, "svc");
  EXPECT_EQ(heartbeats.back().state, aurora::service_status_t::STATE_RUNNING);
  ASSERT_EQ(heartbeats.back().num_counters, 1);
  EXPECT_EQ(heartbeats.back().counter_name[0], "frames");
  EXPECT_EQ(heartbeats.back().counter_value[0], 7);

  const uint8_t junk[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  ASSERT_TRUE(dut_.PublishRaw(channels::kStatus, junk, sizeof(junk)));
  heartbeats.clear();
  ASSERT_TRUE(loop_.RunUntil([&] { return heartbeats.size() >= 2; }, 2.0));
  EXPECT_EQ(heartbeats.back().state, aurora::service_status_t::STATE_DEGRADED);
  EXPECT_EQ(heartbeats.back().decode_failures, 1);
  EXPECT_NE(heartbeats.back().last_error.find("AURORA_STATUS"), std::string::npos);
}

TEST(EventLoopTest, PeriodicOneShotAndCancel) {
  lcm::LCM lcm("memq://");
  EventLoop loop(&lcm);
  int periodic = 0, one_shot = 0, cancelled = 0;
  const double t0 = clock::MonotonicSeconds();
  loop.AddPeriodic(0.01, [&] { ++periodic; });
  loop.AddOneShot(0.02, [&] { ++one_shot; });
  const EventLoop::TimerId id = loop.AddOneShot(0.03, [&] { ++cancelled; });
  loop.Cancel(id);
  // Ten periodic calls, however long a loaded machine takes to give them: each on a grid
  // point of its own, so at least 0.1 s went by and both one-shots were due.
  ASSERT_TRUE(loop.RunUntil([&] { return periodic >= 10; }, 10.0));
  const double elapsed_s = clock::MonotonicSeconds() - t0;
  EXPECT_EQ(one_shot, 1);
  EXPECT_EQ(cancelled, 0);
  // Never more often than the period (missed periods are skipped, not fired in a burst).
  EXPECT_LE(periodic, elapsed_s / 0.01 + 1);
}

// A periodic timer held up by a busy loop skips the periods it missed and goes on on its own
// grid (first due + k period), not on a new grid started where the loop got free.
TEST(EventLoopTest, APeriodicTimerKeepsItsGridAfterTheLoopWasBusy) {
  lcm::LCM lcm("memq://");
  EventLoop loop(&lcm);
  const double period_s = 0.08;
  const double first_due_s = clock::MonotonicSeconds() + period_s;
  std::vector<double> fired_s;
  loop.AddPeriodic(period_s, [&] { fired_s.push_back(clock::MonotonicSeconds()); });
  // Busy from 1.25 to 3.5 periods after the first due time: the calls due then fire late, at
  // 3.5; a grid restarted there would put the next calls half a period off the timer's own.
  // Half a period is also what a late call may lose to a loaded machine (40 ms) before the
  // two cannot be told apart: the calls are late by some ms, never early.
  loop.AddOneShot(1.25 * period_s + period_s, [&] {
    std::this_thread::sleep_for(
        std::chrono::duration<double>(first_due_s + 3.5 * period_s - clock::MonotonicSeconds()));
  });
  loop.RunFor(9 * period_s);
  std::vector<double> phase_ms;  // after the busy spell: how far past its grid point each call
  for (const double t : fired_s) {
    const double k = (t - first_due_s) / period_s;
    if (k > 4) phase_ms.push_back(1e3 * period_s * (k - std::floor(k)));
  }
  ASSERT_GE(phase_ms.size(), 2u);
  std::sort(phase_ms.begin(), phase_ms.end());
  EXPECT_LT(phase_ms[phase_ms.size() / 2], 1e3 * period_s / 2)
      << "the calls after the busy spell are off the timer's grid";
  EXPECT_LE(fired_s.size(), 9u) << "missed periods were fired in a burst";
}

TEST(EventLoopTest, TimerExceptionIsCaughtAndTheLoopGoesOn) {
  lcm::LCM lcm("memq://");
  EventLoop loop(&lcm);
  int after = 0;
  loop.AddOneShot(0.0, [] { throw std::runtime_error("timer boom"); });
  loop.AddOneShot(0.01, [&] { ++after; });
  loop.RunFor(0.05);
  EXPECT_EQ(after, 1);
  EXPECT_EQ(loop.timer_exceptions(), 1);
  EXPECT_NE(loop.last_timer_error().find("timer boom"), std::string::npos);
}

TEST(EventLoopTest, StopFromAnotherThreadEndsRun) {
  lcm::LCM lcm("memq://");
  EventLoop loop(&lcm);
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    loop.Stop();
  });
  const auto t0 = std::chrono::steady_clock::now();
  loop.Run();  // would block forever without Stop()
  stopper.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  EXPECT_TRUE(loop.stop_requested());
}

}  // namespace
}  // namespace aurora::bus
