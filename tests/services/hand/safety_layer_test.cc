#include "services/hand/core/safety_layer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/config/config_loader.h"

namespace aurora::hand {
namespace {

constexpr int64_t kT0 = 1'000'000'000;  // hand time of the tests (us)
constexpr int kStop = 0, kNegX = 1, kNegY = 2, kPosZ = 3;

class SafetyLayerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config::ParseConfigText(
        "backend: SIM\ncontrol_rate_hz: 30\nsegment_duration_s: 6\ncommand_stale_s: 0.5\n"
        "sim_scene_file: \"sim_scene.pbtxt\"\nclock: REAL_TIME\nwatchdog_timeout_s: 1.0\n",
        "inline.pbtxt", &options_);
    dut_ = std::make_unique<SafetyLayer>(options_);
  }

  HandCommand Command(int64_t seq, int axis, int64_t utime = kT0, double duration_s = 0) {
    HandCommand c;
    c.utime = utime;
    c.seq = seq;
    c.source = "planner";
    c.axis = axis;
    c.segment_duration_s = duration_s;
    return c;
  }

  config::HandOptions options_;
  std::unique_ptr<SafetyLayer> dut_;
};

TEST_F(SafetyLayerTest, AcceptsAGoodRotationWithTheDefaultDuration) {
  EXPECT_EQ(dut_->mode(), HandMode::kIdle);
  const Verdict v = dut_->Submit(Command(1, kPosZ), kT0);
  EXPECT_TRUE(v.accepted);
  EXPECT_DOUBLE_EQ(v.segment_duration_s, 6.0);
  EXPECT_EQ(dut_->mode(), HandMode::kRotating);
  EXPECT_TRUE(dut_->Submit(Command(2, kNegY, kT0, 2.5), kT0).accepted);
  EXPECT_EQ(dut_->accepted(), 2);
  dut_->OnSegmentDone();
  EXPECT_EQ(dut_->mode(), HandMode::kIdle);
}

TEST_F(SafetyLayerTest, RefusesMalformedStaleFutureAndOutOfSequenceCommandsWithTheirReason) {
  struct Case {
    HandCommand command;
    Refusal refusal;
    const char* says;
  };
  ASSERT_TRUE(dut_->Submit(Command(10, kPosZ), kT0).accepted);
  const Case cases[] = {
      {Command(11, 7), Refusal::kBadAxis, "bad axis 7"},
      {Command(12, -1), Refusal::kBadAxis, "bad axis -1"},
      {Command(13, kNegX, kT0, -1), Refusal::kBadDuration, "segment_duration_s -1"},
      {Command(14, kNegX, kT0, 1000), Refusal::kBadDuration, "outside the allowed range"},
      {Command(15, kNegX, kT0, std::numeric_limits<double>::quiet_NaN()), Refusal::kBadDuration,
       "segment_duration_s nan"},
      {Command(10, kNegX), Refusal::kOutOfSequence, "out of sequence (last accepted seq 10)"},
      {Command(9, kNegX), Refusal::kOutOfSequence, "out of sequence"},
      {Command(16, kNegX, kT0 - 600'000), Refusal::kStale, "stale, 0.6 s old"},
      {Command(17, kNegX, kT0 + 600'000), Refusal::kFuture, "in the hand's future"},
  };
  int64_t refused = 0;
  for (const Case& c : cases) {
    const Verdict v = dut_->Submit(c.command, kT0);
    EXPECT_FALSE(v.accepted) << c.says;
    EXPECT_EQ(v.refusal, c.refusal) << c.says;
    EXPECT_NE(v.why.find(c.says), std::string::npos) << v.why;
    EXPECT_NE(v.why.find("seq " + std::to_string(c.command.seq)), std::string::npos) << v.why;
    EXPECT_EQ(dut_->last_refusal(), v.why);
    EXPECT_EQ(dut_->refused(), ++refused);
  }
  EXPECT_EQ(dut_->refused(Refusal::kBadAxis), 2);
  EXPECT_EQ(dut_->refused(Refusal::kBadDuration), 3);
  EXPECT_EQ(dut_->refused(Refusal::kOutOfSequence), 2);
  EXPECT_EQ(dut_->refused(Refusal::kStale), 1);
  EXPECT_EQ(dut_->refused(Refusal::kFuture), 1);
  EXPECT_EQ(dut_->refused(Refusal::kMode), 0);
  // Refusals did not consume sequence numbers; within the limits is fine.
  EXPECT_TRUE(dut_->Submit(Command(11, kNegX, kT0 - 400'000), kT0).accepted);
  EXPECT_TRUE(dut_->Submit(Command(12, kNegY, kT0 + 400'000), kT0).accepted);
  EXPECT_EQ(dut_->accepted(), 3);
  EXPECT_EQ(dut_->mode(), HandMode::kRotating);
}

TEST_F(SafetyLayerTest, SequenceIsPerSource) {
  ASSERT_TRUE(dut_->Submit(Command(5, kPosZ), kT0).accepted);
  HandCommand other = Command(1, kNegX);
  other.source = "teleop";
  EXPECT_TRUE(dut_->Submit(other, kT0).accepted);
  EXPECT_FALSE(dut_->Submit(Command(5, kNegX), kT0).accepted);
}

TEST_F(SafetyLayerTest, ARestartedSourceStartsItsSequenceAgainAnEarlierRunIsRefused) {
  HandCommand c = Command(7, kPosZ);
  c.source_session = 100;
  ASSERT_TRUE(dut_->Submit(c, kT0).accepted);
  ASSERT_TRUE(dut_->Submit(Command(0, kStop), kT0).accepted);
  // The same run again at seq 7: refused as out of sequence.
  EXPECT_EQ(dut_->Submit(c, kT0).refusal, Refusal::kOutOfSequence);
  // The planner restarted (a newer session) and counts from 1 again: accepted.
  HandCommand restarted = Command(1, kNegX);
  restarted.source_session = 200;
  ASSERT_TRUE(dut_->Submit(restarted, kT0).accepted) << dut_->last_refusal();
  ASSERT_TRUE(dut_->Submit(Command(0, kStop), kT0).accepted);
  // A command of the earlier run, replayed with a fresh time and a higher seq: refused.
  HandCommand replayed = Command(9, kNegY);
  replayed.source_session = 100;
  const Verdict v = dut_->Submit(replayed, kT0);
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.refusal, Refusal::kEarlierSession);
  EXPECT_NE(v.why.find("earlier run of 'planner'"), std::string::npos) << v.why;
  // The new run goes on at seq 2.
  restarted.seq = 2;
  EXPECT_TRUE(dut_->Submit(restarted, kT0).accepted);
  EXPECT_EQ(dut_->refused(Refusal::kEarlierSession), 1);
}

TEST_F(SafetyLayerTest, WatchdogStopsWhenTheSourceGoesSilentAndAStopReArms) {
  ASSERT_TRUE(dut_->Submit(Command(1, kPosZ), kT0).accepted);
  EXPECT_FALSE(dut_->CheckWatchdog(kT0 + 900'000));
  dut_->OnHeartbeat("planner", kT0 + 900'000);         // alive
  dut_->OnHeartbeat("someone_else", kT0 + 1'800'000);  // not the source
  EXPECT_FALSE(dut_->CheckWatchdog(kT0 + 1'800'000));
  EXPECT_TRUE(dut_->CheckWatchdog(kT0 + 1'950'000));
  EXPECT_EQ(dut_->mode(), HandMode::kStopped);
  EXPECT_EQ(dut_->watchdog_stops(), 1);
  EXPECT_NE(dut_->stop_reason().find("watchdog: no command or heartbeat from 'planner' for 1.05 s"),
            std::string::npos)
      << dut_->stop_reason();
  EXPECT_FALSE(dut_->CheckWatchdog(kT0 + 5'000'000));  // once
  // Latched: a rotation is refused until a STOP re-arms the hand.
  const Verdict v = dut_->Submit(Command(2, kNegX, kT0 + 2'000'000), kT0 + 2'000'000);
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.refusal, Refusal::kMode);
  EXPECT_NE(v.why.find("STOPPED"), std::string::npos) << v.why;
  EXPECT_TRUE(dut_->Submit(Command(3, kStop, kT0 + 2'000'000), kT0 + 2'000'000).accepted);
  EXPECT_EQ(dut_->mode(), HandMode::kIdle);
  EXPECT_EQ(dut_->stop_reason(), "");
  EXPECT_TRUE(dut_->Submit(Command(4, kNegX, kT0 + 2'000'000), kT0 + 2'000'000).accepted);
  // Not rotating: no watchdog.
  dut_->OnSegmentDone();
  EXPECT_FALSE(dut_->CheckWatchdog(kT0 + 60'000'000));
}

TEST_F(SafetyLayerTest, EstopRefusesRotationsButAcceptsStop) {
  ASSERT_TRUE(dut_->Submit(Command(1, kPosZ), kT0).accepted);
  dut_->EngageEstop("line 3 low");
  EXPECT_EQ(dut_->mode(), HandMode::kEstop);
  EXPECT_EQ(dut_->stop_reason(), "e-stop: line 3 low");
  const Verdict v = dut_->Submit(Command(2, kNegX), kT0);
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.refusal, Refusal::kMode);
  EXPECT_NE(v.why.find("ESTOP"), std::string::npos);
  // A STOP is always accepted: in e-stop, stale, out of sequence.
  EXPECT_TRUE(dut_->Submit(Command(3, kStop), kT0).accepted);
  EXPECT_TRUE(dut_->Submit(Command(1, kStop, kT0 - 60'000'000), kT0).accepted);
  EXPECT_EQ(dut_->mode(), HandMode::kEstop);  // STOP does not clear the e-stop
  EXPECT_EQ(dut_->refused(Refusal::kMode), 1);
  // Release: latched STOPPED until a STOP.
  EXPECT_TRUE(dut_->ReleaseEstop());
  EXPECT_FALSE(dut_->ReleaseEstop());
  EXPECT_EQ(dut_->mode(), HandMode::kStopped);
  EXPECT_FALSE(dut_->Submit(Command(4, kNegX), kT0).accepted);
  EXPECT_TRUE(dut_->Submit(Command(5, kStop), kT0).accepted);
  EXPECT_TRUE(dut_->Submit(Command(6, kNegX), kT0).accepted);
  EXPECT_EQ(dut_->mode(), HandMode::kRotating);
}

TEST_F(SafetyLayerTest, FaultIsTerminal) {
  dut_->SetFault("servo 7 overheated");
  EXPECT_EQ(dut_->mode(), HandMode::kFault);
  EXPECT_FALSE(dut_->Submit(Command(1, kPosZ), kT0).accepted);
  EXPECT_TRUE(dut_->Submit(Command(2, kStop), kT0).accepted);
  EXPECT_EQ(dut_->mode(), HandMode::kFault);
  dut_->EngageEstop("x");
  EXPECT_EQ(dut_->mode(), HandMode::kFault);
  EXPECT_EQ(dut_->stop_reason(), "fault: servo 7 overheated");
}

}  // namespace
}  // namespace aurora::hand
