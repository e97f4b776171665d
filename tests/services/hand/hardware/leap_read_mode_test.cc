// The LEAP backend's read modes against the emulated servos: SYNC_READ, FAST_SYNC_READ (0x8A)
// and AUTO (fast when every servo's firmware has it), the faults in the combined answer (a
// silent servo, a bad CRC) counted and named exactly as for sync read, and the control loop's
// tick time in each mode (FIGURE lines: the README's read-mode figures come from here).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "common/config/config_loader.h"
#include "services/hand/core/leap_hand_backend.h"
#include "tests/services/hand/hardware/dynamixel_emulator.h"
#include "tests/services/hand/hardware/leap_error_of.h"
#include "tests/services/hand/joint_limits_text.h"

namespace aurora::hand {
namespace {

using ::testing::HasSubstr;

config::HandOptions Options(const std::string& device, const std::string& leap,
                            double reply_timeout_ms = 20) {
  config::HandOptions o;
  config::ParseConfigText(
      "backend: LEAP\ncontrol_rate_hz: 100\nsegment_duration_s: 6\n"
      "clock: REAL_TIME\n" +
          JointLimitsText(1.2, 1.2) + "leap { device: \"" + device + "\" " + leap +
          " realtime_priority: 20 reply_timeout_ms: " + std::to_string(reply_timeout_ms) + " }\n",
      "hand_leap_test.pbtxt", &o);
  return o;
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::min<double>(v.size() - 1, p * (v.size() - 1) + 0.5))];
}

TEST(LeapReadModeTest, AutoUsesFastSyncReadWhenEveryFirmwareHasIt) {
  testing::DynamixelEmulator emu;  // firmware v52 everywhere
  LeapHandBackend b(Options(emu.device(), "read_mode: AUTO"), "x.pbtxt");
  EXPECT_TRUE(b.fast_sync_read());
  EXPECT_EQ(b.read_mode_note(), "");
  EXPECT_EQ(b.firmware()[5], 52);
  const int64_t sync_before = emu.sync_reads(), fast_before = emu.fast_sync_reads();
  for (int i = 0; i < 10; ++i) b.Step(0.01);
  EXPECT_EQ(emu.sync_reads(), sync_before);
  EXPECT_EQ(emu.fast_sync_reads() - fast_before, 10);
  EXPECT_TRUE(b.reading().reading_fresh);
  EXPECT_EQ(b.reading().reads_failed, 0);
}

TEST(LeapReadModeTest, AutoFallsBackToSyncReadAndNamesTheOldFirmware) {
  testing::DynamixelEmulator emu;
  emu.SetFirmware(10, 45);
  LeapHandBackend b(Options(emu.device(), "read_mode: AUTO"), "x.pbtxt");
  EXPECT_FALSE(b.fast_sync_read());
  EXPECT_THAT(b.read_mode_note(), HasSubstr("servo id 10 (joint 10 (ring PIP), firmware v45)"));
  const int64_t fast_before = emu.fast_sync_reads();
  for (int i = 0; i < 5; ++i) b.Step(0.01);
  EXPECT_EQ(emu.fast_sync_reads(), fast_before);
  EXPECT_TRUE(b.reading().reading_fresh);
}

TEST(LeapReadModeTest, ForcedFastSyncReadOnOldFirmwareStopsTheStartUpNamingTheServo) {
  testing::DynamixelEmulator emu;
  emu.SetFirmware(3, 41);
  const std::string e = LeapErrorOf(Options(emu.device(), "read_mode: FAST_SYNC_READ"));
  EXPECT_THAT(e, HasSubstr("field 'leap.read_mode' FAST_SYNC_READ needs firmware v46"));
  EXPECT_THAT(e, HasSubstr("servo id 3 (joint 3 (index DIP), firmware v41)"));
  EXPECT_THAT(e, HasSubstr("the hand was not started"));
  for (int id = 0; id < 16; ++id) EXPECT_FALSE(emu.TorqueOn(id));
}

TEST(LeapReadModeTest, SyncReadModeNeverSendsFastSyncRead) {
  testing::DynamixelEmulator emu;
  LeapHandBackend b(Options(emu.device(), "read_mode: SYNC_READ"), "x.pbtxt");
  EXPECT_FALSE(b.fast_sync_read());
  for (int i = 0; i < 5; ++i) b.Step(0.01);
  EXPECT_EQ(emu.fast_sync_reads(), 0);
  EXPECT_GT(emu.sync_reads(), 5);
  EXPECT_TRUE(b.reading().reading_fresh);
}

// The same faults give the same counts and names in both modes.
class LeapReadModeFaultTest : public ::testing::TestWithParam<std::string> {};

TEST_P(LeapReadModeFaultTest, ASilentServoInsideTheAnswerIsNamedCountedThenStopsTheHand) {
  testing::DynamixelEmulator emu;
  LeapHandBackend b(Options(emu.device(), "read_mode: " + GetParam() + " max_missed_reads: 3"),
                    "x.pbtxt");
  b.StartSegment(sim::Axis::kNegX, 5.0);
  for (int i = 0; i < 5; ++i) b.Step(0.01);
  ASSERT_TRUE(b.reading().reading_fresh);
  emu.SetSilent(6, true);  // in the middle of the answer (ids 0..15 in order)
  b.Step(0.01);
  EXPECT_FALSE(b.reading().reading_fresh);
  EXPECT_EQ(b.reading().reads_failed, 1);
  EXPECT_EQ(b.reading().reads_stale, 1);  // only servo 6 carried over
  EXPECT_THAT(b.reading().hardware_status,
              HasSubstr("servo id 6 (joint 6 (middle PIP)): no answer"));
  b.Step(0.01);
  b.Step(0.01);
  EXPECT_THAT(b.reading().fault,
              HasSubstr("servo id 6 (joint 6 (middle PIP)) stopped answering (3 control ticks"));
  EXPECT_EQ(b.reading().reads_failed, 3);
  EXPECT_EQ(b.reading().reads_stale, 3);
  EXPECT_FALSE(b.reading().rotating);
}

TEST_P(LeapReadModeFaultTest, ABadCrcCostsThatServoOnlyAndIsCounted) {
  testing::DynamixelEmulator emu;
  LeapHandBackend b(Options(emu.device(), "read_mode: " + GetParam() + " max_missed_reads: 5"),
                    "x.pbtxt");
  for (int i = 0; i < 3; ++i) b.Step(0.01);
  const int64_t crc_before = b.bus().crc_errors();
  emu.SetBadCrc(0, true);  // the first block of the combined answer
  for (int i = 0; i < 3; ++i) b.Step(0.01);
  EXPECT_EQ(b.bus().crc_errors() - crc_before, 3);
  EXPECT_EQ(b.reading().reads_failed, 3);
  EXPECT_EQ(b.reading().reads_stale, 3);
  EXPECT_THAT(b.reading().hardware_status, HasSubstr("servo id 0 (joint 0 (index MCP side))"));
  EXPECT_EQ(b.reading().fault, "");
  emu.SetBadCrc(0, false);
  b.Step(0.01);
  EXPECT_TRUE(b.reading().reading_fresh);
}

INSTANTIATE_TEST_SUITE_P(Modes, LeapReadModeFaultTest,
                         ::testing::Values("SYNC_READ", "FAST_SYNC_READ"));

// The control loop at 100 Hz with each read mode, then as fast as it goes, on the emulator
// with its wire-time model (a pty by itself passes bytes in no time: what Fast Sync Read saves
// is wire time, 16 status packets' headers and CRCs).
TEST(LeapReadModeTest, ControlLoopRateAndTickTimePerReadMode) {
  for (const std::string mode : {"SYNC_READ", "FAST_SYNC_READ"}) {
    SCOPED_TRACE(mode);
    testing::DynamixelEmulator::Options eo;
    eo.wire_time = true;  // 4 Mbaud, 10 bits a byte, one packet at a time
    testing::DynamixelEmulator emu(eo);
    LeapHandBackend b(Options(emu.device(), "read_mode: " + mode, 8), "x.pbtxt");
    b.StartSegment(sim::Axis::kNegX, 30.0);
    std::vector<double> work_ms, period_ms;
    auto next = std::chrono::steady_clock::now();
    auto last = next;
    for (int i = 0; i < 200; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      if (i > 0) period_ms.push_back(std::chrono::duration<double, std::milli>(t0 - last).count());
      last = t0;
      b.Step(0.01);
      work_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      next += std::chrono::milliseconds(10);
      std::this_thread::sleep_until(next);
    }
    const int64_t failed_paced = b.reading().reads_failed;
    // Free-running: the tick rate the read mode allows.
    const auto f0 = std::chrono::steady_clock::now();
    int free_ticks = 0;
    while (std::chrono::steady_clock::now() - f0 < std::chrono::milliseconds(1000)) {
      b.Step(0.001);
      ++free_ticks;
    }
    const double free_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - f0).count();
    double mean = 0, var = 0;
    for (double p : period_ms) mean += p;
    mean /= static_cast<double>(period_ms.size());
    for (double p : period_ms) var += (p - mean) * (p - mean);
    std::printf(
        "FIGURE leap_read_mode mode=%s rate_hz=%.1f period_sd_ms=%.3f period_max_ms=%.2f "
        "tick_work_ms p50=%.3f p99=%.3f max=%.3f failed=%lld/200 free_running_hz=%.0f "
        "free_failed=%lld/%d\n",
        mode.c_str(), 1e3 / mean, std::sqrt(var / static_cast<double>(period_ms.size())),
        Percentile(period_ms, 1.0), Percentile(work_ms, 0.5), Percentile(work_ms, 0.99),
        Percentile(work_ms, 1.0), static_cast<long long>(failed_paced), free_ticks / free_s,
        static_cast<long long>(b.reading().reads_failed - failed_paced), free_ticks);
    EXPECT_NEAR(1e3 / mean, 100, 5);
    EXPECT_LE(failed_paced, 10);  // (a loaded machine delays a pty's bytes now and then)
    EXPECT_EQ(b.reading().fault, "");
    EXPECT_GT(free_ticks, 100);
  }
}

}  // namespace
}  // namespace aurora::hand
