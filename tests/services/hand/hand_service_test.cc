#include "services/hand/hand_service.h"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iterator>
#include <string>
#include <vector>

#include "common/clock/clock.h"
#include "common/geometry/angles.h"
#include "common/testing/hand_commands.h"
#include "common/testing/service_fixture.h"
#include "common/wire/pose_wire.h"

namespace aurora::hand {
namespace {

using aurora::hand_command_t;
using aurora::hand_state_t;
using geometry::DegToRad;
using geometry::kPi;

const char* kExactSim =
    "sim { axis_wobble_deg: 0 rate_jitter: 0 drift_mm_per_s: 0 slip_rate_hz: 0 }\n";

std::string RealTimeConfig(const std::string& extra = "") {
  return std::string(
             "backend: SIM\ncontrol_rate_hz: 100\nsegment_duration_s: 6\n"
             "sim_scene_file: \"sim_scene.pbtxt\"\nclock: REAL_TIME\n") +
         kExactSim + extra;
}

hand_command_t Command(int64_t seq, int8_t axis, int64_t utime, double duration_s = 0,
                       const std::string& source = "test") {
  return testing::RotationCommand(utime, seq, axis, duration_s, source);
}

class HandServiceRealTimeTest : public testing::ServiceFixture<HandService, config::HandOptions> {};

// The real-time tests bound what a loaded machine cannot break: counts of messages, the sim
// clock (a tick steps the sim by one period, however late it fires) and the hand's own stamps;
// a wall-clock interval is only ever bounded from the side that a slow machine makes longer.
TEST_F(HandServiceRealTimeTest, PublishesAtTheControlRateWithJointsTactileAndTruth) {
  auto states = Capture<hand_state_t>(channels::kHandState);
  const int64_t before_utime = clock::WallClockUtime();
  const double t0 = clock::MonotonicSeconds();
  Start(RealTimeConfig());
  ASSERT_TRUE(SpinUntil([&] { return states->size() >= 30; }, 10.0));
  const double spun_s = clock::MonotonicSeconds() - t0;
  const int64_t after_utime = clock::WallClockUtime();
  // Never faster than 100 Hz: a tick that fires late is skipped, not caught up in a burst, so
  // at most one state per 10 ms slot of the loop's grid, however busy the machine was.
  EXPECT_LE(states->size(), static_cast<size_t>(spun_s * 100 + 2));
  for (size_t i = 0; i < states->size(); ++i) EXPECT_EQ((*states)[i].seq, static_cast<int64_t>(i));
  // Stamped with the wall clock at the tick: within the test's own readings, in order.
  EXPECT_GE(states->front().utime, before_utime);
  EXPECT_LE(states->back().utime, after_utime);
  for (size_t i = 1; i < states->size(); ++i) EXPECT_GT((*states)[i].utime, (*states)[i - 1].utime);
  const hand_state_t& s = states->back();
  EXPECT_EQ(s.mode, hand_state_t::MODE_IDLE);
  EXPECT_EQ(s.backend, "sim");
  EXPECT_EQ(s.tick, -1);
  EXPECT_EQ(s.command_seq, -1);
  EXPECT_EQ(s.axis, hand_command_t::AXIS_STOP);
  // 16 joints (the hold pose is not all zero) and 16 tactile channels, some in contact.
  double joint_sum = 0;
  for (double q : s.joint_position_rad) joint_sum += std::abs(q);
  EXPECT_GT(joint_sum, 0.1);
  int contacts = 0;
  for (bool t : s.tactile) contacts += t;
  EXPECT_GT(contacts, 0);
  // The truth: the object at rest above the palm centre.
  ASSERT_TRUE(s.has_truth);
  const Eigen::Isometry3d X_WO = wire::FromLcm(s.X_WO_true);
  EXPECT_NEAR(X_WO.translation().head<2>().norm(), 0.0, 1e-12);
  EXPECT_GT(X_WO.translation().z(), 0.01);
  EXPECT_TRUE(X_WO.linear().isApprox(Eigen::Matrix3d::Identity()));
  EXPECT_EQ(s.X_WO_true.utime, s.utime);
  // Every tick published (the last may still be on its way to the probe).
  EXPECT_NEAR(status_->CounterValue("ticks"), static_cast<int64_t>(states->size()), 1);
}

TEST_F(HandServiceRealTimeTest, ProgressRunsFromZeroToOneOverASegmentAndEndsDone) {
  auto states = Capture<hand_state_t>(channels::kHandState);
  Start(RealTimeConfig());
  Publish(channels::kHandCommand,
          Command(1, hand_command_t::AXIS_POS_Z, clock::WallClockUtime(), 0.5));
  ASSERT_TRUE(SpinUntil([&] { return !states->empty() && states->back().segment_done; }, 20.0));
  // The segment's states: the first that shows the command to the one that ends it.
  size_t first = 0;
  while (states->at(first).command_seq != 1) ++first;
  const Eigen::Isometry3d X_start = wire::FromLcm(states->at(first).X_WO_true);
  // 0.5 s at 100 Hz: 50 ticks of 10 ms sim time each (whatever the wall clock did).
  const size_t n = states->size() - first;
  EXPECT_EQ(n, 50u);
  float last_progress = 0;
  for (size_t i = first; i < states->size(); ++i) {
    const hand_state_t& s = states->at(i);
    EXPECT_EQ(s.command_seq, 1);
    EXPECT_EQ(s.axis, hand_command_t::AXIS_POS_Z);
    EXPECT_GE(s.segment_progress, last_progress);
    last_progress = s.segment_progress;
    const bool end = i + 1 == states->size();
    EXPECT_EQ(s.segment_done, end) << i;
    EXPECT_EQ(s.mode, end ? hand_state_t::MODE_IDLE : hand_state_t::MODE_ROTATING) << i;
  }
  EXPECT_NEAR(states->at(first).segment_progress, 1.0 / 50, 1e-6);
  EXPECT_FLOAT_EQ(states->back().segment_progress, 1.0f);
  // 30 deg/s for 0.5 s about +z (no slip configured), about the object's centre.
  const Eigen::Isometry3d X_end = wire::FromLcm(states->back().X_WO_true);
  const Eigen::AngleAxisd turned(X_end.linear() * X_start.linear().transpose());
  EXPECT_NEAR(turned.angle(), DegToRad(15) * 49 / 50, 1e-6);
  EXPECT_NEAR(turned.axis().z(), 1.0, 1e-9);
  EXPECT_NEAR((X_end.translation() - X_start.translation()).norm(), 0.0, 1e-9);
  // The fingers gaited.
  EXPECT_NE(states->at(first + 25).joint_position_rad[0], states->at(first).joint_position_rad[0]);
  // It stays done and idle.
  Spin(0.1);
  EXPECT_TRUE(states->back().segment_done);
  EXPECT_EQ(states->back().mode, hand_state_t::MODE_IDLE);
  EXPECT_TRUE(wire::FromLcm(states->back().X_WO_true).isApprox(X_end));
}

// A sim hand killed mid-segment and started again in the same run folder ($AURORA_RUN_DIR):
// the object goes on from where it was (not from the scene's start pose), the segment runs
// to its end and the executed command stays refused. Each life has its own bus, as a process.
class HandRestartTest : public HandServiceRealTimeTest {
 protected:
  struct Life {
    std::unique_ptr<bus::Bus> bus;
    std::unique_ptr<bus::StatusReporter> status;
    std::unique_ptr<HandService> dut;
  };
  HandRestartTest()
      : run_dir_(std::filesystem::temp_directory_path() /
                 ("aurora_hand_restart_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(run_dir_);
    std::filesystem::create_directories(run_dir_);
    ::setenv("AURORA_RUN_DIR", run_dir_.c_str(), 1);
  }
  ~HandRestartTest() override {
    ::unsetenv("AURORA_RUN_DIR");
    std::filesystem::remove_all(run_dir_);
  }
  Life StartLife() {
    Life life;
    const std::string path = std::string(AURORA_TEST_CONFIG_DIR) + "/inline.pbtxt";
    config::HandOptions options;
    config::ParseConfigText(RealTimeConfig("watchdog_timeout_s: 5\n"), path, &options);
    life.bus = std::make_unique<bus::Bus>(&lcm_, bus::BusOptions{"hand", 3600, 1000});
    life.status = std::make_unique<bus::StatusReporter>("hand", 1.0, life.bus.get(), &loop_);
    life.dut = std::make_unique<HandService>(
        options, bus::ServiceContext{path, life.bus.get(), &loop_, life.status.get()});
    return life;
  }
  std::filesystem::path run_dir_;
};

TEST_F(HandRestartTest, TheObjectGoesOnFromWhereItWasAndTheSegmentRunsToItsEnd) {
  auto states = Capture<hand_state_t>(channels::kHandState);
  size_t first = 0;
  Eigen::Isometry3d X_start, X_killed;
  {
    Life life = StartLife();
    Publish(channels::kHandCommand,
            Command(1, hand_command_t::AXIS_POS_Z, clock::WallClockUtime(), 1.0));
    ASSERT_TRUE(
        SpinUntil([&] { return !states->empty() && states->back().segment_progress > 0.4; }));
    while (states->at(first).command_seq != 1) ++first;
    X_start = wire::FromLcm(states->at(first).X_WO_true);
    X_killed = wire::FromLcm(states->back().X_WO_true);
  }  // kill -9: nothing more from it
  // A state it published just before may still be on the bus: take the last one delivered.
  Spin(0.2);
  const size_t killed_at = states->size();
  X_killed = wire::FromLcm(states->back().X_WO_true);
  const Eigen::AngleAxisd turned_before(X_killed.linear() * X_start.linear().transpose());
  ASSERT_GT(turned_before.angle(), DegToRad(11));
  Spin(0.1);  // down
  EXPECT_EQ(states->size(), killed_at);
  Life life = StartLife();
  ASSERT_TRUE(SpinUntil([&] { return states->size() > killed_at; }));
  EXPECT_EQ(life.status->CounterValue("restored_from_checkpoint"), 1);
  const hand_state_t& back = states->at(killed_at);
  EXPECT_EQ(back.command_seq, 1);
  EXPECT_EQ(back.mode, hand_state_t::MODE_ROTATING);
  EXPECT_GT(back.seq, states->at(killed_at - 1).seq);  // the state numbers go on
  // Where it was (at most a tick of motion on), not at the start pose.
  const Eigen::AngleAxisd jump(wire::FromLcm(back.X_WO_true).linear() *
                               X_killed.linear().transpose());
  EXPECT_LT(jump.angle(), DegToRad(0.7));
  // The executed command stays refused; the segment runs to its end.
  Publish(channels::kHandCommand,
          Command(1, hand_command_t::AXIS_NEG_X, clock::WallClockUtime(), 1.0));
  ASSERT_TRUE(SpinUntil([&] { return states->back().segment_done; }, 20.0));
  EXPECT_EQ(life.status->CounterValue("refused_out_of_sequence"), 1);
  EXPECT_EQ(states->back().command_seq, 1);
  // 30 deg/s for the 1 s segment in all, across the two lives (one tick of 100 is the first
  // state's).
  const Eigen::AngleAxisd turned(wire::FromLcm(states->back().X_WO_true).linear() *
                                 X_start.linear().transpose());
  EXPECT_NEAR(turned.angle(), DegToRad(30) * 99 / 100, DegToRad(0.35));
  EXPECT_NEAR(turned.axis().z(), 1.0, 1e-9);
}

TEST_F(HandServiceRealTimeTest, RefusesBadCommandsCountsThemAndAcceptsTheNextGoodOne) {
  auto states = Capture<hand_state_t>(channels::kHandState);
  Start(RealTimeConfig());
  const int64_t now = clock::WallClockUtime();
  PublishBytes(channels::kHandCommand, std::vector<uint8_t>(200, 0xA5));
  PublishBytes(channels::kHandCommand, {1, 2, 3});
  Publish(channels::kHandCommand, Command(1, 9, now));                               // bad axis
  Publish(channels::kHandCommand, Command(2, hand_command_t::AXIS_NEG_X, now, 99));  // duration
  Publish(channels::kHandCommand, Command(3, hand_command_t::AXIS_NEG_X, now - 5'000'000));
  Publish(channels::kHandCommand, Command(4, hand_command_t::AXIS_NEG_X, now + 5'000'000));
  Publish(channels::kHandCommand, Command(5, hand_command_t::AXIS_NEG_Y, now));  // good
  Publish(channels::kHandCommand, Command(5, hand_command_t::AXIS_POS_Z, now));  // repeated seq
  ASSERT_TRUE(SpinUntil([&] { return service_bus_.counters().received >= 8; }));
  // The next state shows the good command.
  ASSERT_TRUE(SpinUntil([&] { return !states->empty() && states->back().command_seq == 5; }));
  EXPECT_EQ(service_bus_.counters().decode_failures, 2);
  EXPECT_EQ(status_->CounterValue("commands_received"), 6);
  EXPECT_EQ(status_->CounterValue("commands_accepted"), 1);
  EXPECT_EQ(status_->CounterValue("commands_refused"), 5);
  EXPECT_EQ(status_->CounterValue("refused_bad_axis"), 1);
  EXPECT_EQ(status_->CounterValue("refused_bad_duration"), 1);
  EXPECT_EQ(status_->CounterValue("refused_stale"), 1);
  EXPECT_EQ(status_->CounterValue("refused_future"), 1);
  EXPECT_EQ(status_->CounterValue("refused_out_of_sequence"), 1);
  ASSERT_FALSE(states->empty());
  const hand_state_t& s = states->back();
  EXPECT_EQ(s.commands_refused, 5);
  EXPECT_NE(s.last_refusal.find("out of sequence"), std::string::npos) << s.last_refusal;
  // The good command runs.
  EXPECT_EQ(s.mode, hand_state_t::MODE_ROTATING);
  EXPECT_EQ(s.command_seq, 5);
  EXPECT_EQ(s.axis, hand_command_t::AXIS_NEG_Y);
  // Still publishing.
  const size_t before = states->size();
  EXPECT_TRUE(SpinUntil([&] { return states->size() > before + 5; }));
  // The heartbeat names the refusal.
  auto status = Capture<aurora::service_status_t>(channels::kStatus);
  status_->PublishNow();
  ASSERT_TRUE(SpinUntil([&] { return !status->empty(); }));
  EXPECT_EQ(status->back().state, aurora::service_status_t::STATE_DEGRADED);
  EXPECT_NE(status->back().last_error.find("refused command seq 5"), std::string::npos)
      << status->back().last_error;
}

TEST_F(HandServiceRealTimeTest, WatchdogStopsTheHandWhenTheSourceGoesSilent) {
  auto states = Capture<hand_state_t>(channels::kHandState);
  // 0.5 s: ten times the gap between the heartbeats below.
  Start(RealTimeConfig("watchdog_timeout_s: 0.5\n"));
  const int64_t sent_utime = clock::WallClockUtime();
  Publish(channels::kHandCommand, Command(1, hand_command_t::AXIS_POS_Z, sent_utime, 5));
  ASSERT_TRUE(SpinUntil(
      [&] { return !states->empty() && states->back().mode == hand_state_t::MODE_STOPPED; }));
  // By the hand's own stamps: the first state that shows the command came after the hand took
  // it, the stop came more than 0.5 s after it was sent, and the last rotating state at most
  // 0.5 s after the hand took it (the first tick past the limit stopped it).
  size_t first = 0;
  while (states->at(first).command_seq != 1) ++first;
  size_t stop = first;
  while (states->at(stop).mode != hand_state_t::MODE_STOPPED) ++stop;
  ASSERT_GT(stop, first);
  EXPECT_EQ(states->at(stop - 1).mode, hand_state_t::MODE_ROTATING);
  EXPECT_GT(states->at(stop).utime - sent_utime, 500'000);
  EXPECT_LE(states->at(stop - 1).utime - states->at(first).utime, 500'000);
  const hand_state_t& s = states->back();
  EXPECT_NE(s.fault_reason.find("watchdog: no command or heartbeat from 'test'"), std::string::npos)
      << s.fault_reason;
  EXPECT_EQ(s.axis, hand_command_t::AXIS_STOP);
  EXPECT_EQ(status_->CounterValue("watchdog_stops"), 1);
  // The object no longer moves.
  const Eigen::Isometry3d X_stopped = wire::FromLcm(s.X_WO_true);
  Spin(0.1);
  EXPECT_TRUE(wire::FromLcm(states->back().X_WO_true).isApprox(X_stopped, 0));
  EXPECT_EQ(states->back().mode, hand_state_t::MODE_STOPPED);

  // Latched until a STOP; then heartbeats of the source keep a rotation going.
  Publish(channels::kHandCommand, Command(2, hand_command_t::AXIS_NEG_X, clock::WallClockUtime()));
  Publish(channels::kHandCommand, Command(3, hand_command_t::AXIS_STOP, clock::WallClockUtime()));
  Publish(channels::kHandCommand,
          Command(4, hand_command_t::AXIS_NEG_X, clock::WallClockUtime(), 5));
  for (int i = 0; i < 10; ++i) {
    aurora::service_status_t heartbeat{};
    heartbeat.service = "test";
    heartbeat.state = aurora::service_status_t::STATE_RUNNING;
    Publish(channels::kStatus, heartbeat);
    Spin(0.05);
  }
  EXPECT_EQ(status_->CounterValue("refused_mode"), 1);
  EXPECT_EQ(states->back().mode, hand_state_t::MODE_ROTATING);
  EXPECT_EQ(states->back().command_seq, 4);
  EXPECT_EQ(status_->CounterValue("watchdog_stops"), 1);
  // Heartbeats stop: the watchdog stops it again.
  ASSERT_TRUE(SpinUntil([&] { return states->back().mode == hand_state_t::MODE_STOPPED; }, 10.0));
  EXPECT_EQ(status_->CounterValue("watchdog_stops"), 2);
}

TEST_F(HandServiceRealTimeTest, EstopRefusesCommandsButAcceptsStop) {
  auto states = Capture<hand_state_t>(channels::kHandState);
  Start(RealTimeConfig());
  Publish(channels::kHandCommand,
          Command(1, hand_command_t::AXIS_POS_Z, clock::WallClockUtime(), 5));
  ASSERT_TRUE(SpinUntil([&] { return status_->CounterValue("commands_accepted") == 1; }));
  dut_->EngageEstop("test line");
  Publish(channels::kHandCommand, Command(2, hand_command_t::AXIS_NEG_Y, clock::WallClockUtime()));
  Publish(channels::kHandCommand, Command(3, hand_command_t::AXIS_STOP, clock::WallClockUtime()));
  ASSERT_TRUE(SpinUntil([&] { return status_->CounterValue("commands_received") == 3; }));
  ASSERT_TRUE(SpinUntil([&] { return !states->empty() && states->back().command_seq == 3; }));
  EXPECT_EQ(status_->CounterValue("refused_mode"), 1);
  EXPECT_EQ(status_->CounterValue("commands_accepted"), 2);
  const hand_state_t& s = states->back();
  EXPECT_EQ(s.mode, hand_state_t::MODE_ESTOP);
  EXPECT_EQ(s.fault_reason, "e-stop: test line");
  EXPECT_EQ(s.command_seq, 3);
  EXPECT_FALSE(dut_->backend().reading().rotating);
}

TEST_F(HandServiceRealTimeTest, TheSceneAndTheClockAreRequired) {
  try {
    Start("backend: SIM\ncontrol_rate_hz: 30\nsegment_duration_s: 6\nclock: REAL_TIME\n");
    ADD_FAILURE() << "no ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("inline.pbtxt: missing required field 'sim_scene_file'"),
              std::string::npos)
        << e.what();
  }
  try {
    Start(
        "backend: SIM\ncontrol_rate_hz: 30\nsegment_duration_s: 6\n"
        "sim_scene_file: \"sim_scene.pbtxt\"\n");
    ADD_FAILURE() << "no ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(
        std::string(e.what()).find("missing required field 'clock' (one of REAL_TIME, LOCKSTEP)"),
        std::string::npos)
        << e.what();
  }
}

TEST_F(HandServiceRealTimeTest, ABadSceneIsAConfigErrorNamingTheFile) {
  EXPECT_THROW(Start("backend: SIM\ncontrol_rate_hz: 30\nsegment_duration_s: 6\n"
                     "sim_scene_file: \"no_such_scene.pbtxt\"\nclock: REAL_TIME\n"),
               config::ConfigError);
  EXPECT_THROW(Start("backend: SIM\ncontrol_rate_hz: 30\nsegment_duration_s: 6\n"
                     "sim_scene_file: \"sim_scene.pbtxt\"\nclock: LOCKSTEP\n"
                     "watchdog_timeout_s: 2\n"),
               config::ConfigError);
}

// --- LOCKSTEP.

constexpr int64_t kStartUtime = 5'000'000;

// The lockstep timeout is long (5 s) where a test counts on none firing while it spins.
std::string LockstepConfig(const std::string& sim = kExactSim,
                           const std::string& lockstep_timeout_s = "5") {
  return std::string(
             "backend: SIM\ncontrol_rate_hz: 30\nsegment_duration_s: 6\n"
             "sim_scene_file: \"sim_scene.pbtxt\"\nclock: LOCKSTEP\n"
             "sim_start_utime: 5000000\nlockstep_timeout_s: ") +
         lockstep_timeout_s + "\nwatchdog_timeout_s: 10\n" + sim;
}

int64_t TickUtime(int64_t k) { return kStartUtime + std::llround(k * 1e6 / 30); }

aurora::object_pose_t Ack(int64_t utime) {
  aurora::object_pose_t p{};
  p.utime = utime;
  return p;
}

class HandServiceLockstepTest : public testing::ServiceFixture<HandService, config::HandOptions> {};

TEST_F(HandServiceLockstepTest, AdvancesOneTickPerAckAndPausesAtTheSegmentsEnd) {
  auto states = Capture<hand_state_t>(channels::kHandState);
  Start(LockstepConfig());
  ASSERT_TRUE(SpinUntil([&] { return !states->empty(); }));
  Spin(0.1);
  ASSERT_EQ(states->size(), 1u);
  EXPECT_EQ(states->at(0).tick, 0);
  EXPECT_EQ(states->at(0).utime, kStartUtime);
  EXPECT_EQ(states->at(0).mode, hand_state_t::MODE_IDLE);

  // Before the first command an ack does not advance it.
  Publish(channels::kObjectPose, Ack(kStartUtime));
  Spin(0.1);
  ASSERT_EQ(states->size(), 1u);

  // A command: tick 1 (tick 0 was consumed). 0.2 s = 6 ticks.
  Publish(channels::kHandCommand, Command(1, hand_command_t::AXIS_POS_Z, kStartUtime, 0.2));
  ASSERT_TRUE(SpinUntil([&] { return states->size() == 2; }));
  for (int64_t k = 1; k <= 6; ++k) {
    ASSERT_EQ(states->size(), static_cast<size_t>(k + 1));
    const hand_state_t& s = states->back();
    EXPECT_EQ(s.tick, k);
    EXPECT_EQ(s.seq, k);
    EXPECT_EQ(s.utime, TickUtime(k));
    EXPECT_NEAR(s.segment_progress, k / 6.0, 1e-6);
    EXPECT_EQ(s.segment_done, k == 6);
    EXPECT_EQ(s.mode, k == 6 ? hand_state_t::MODE_IDLE : hand_state_t::MODE_ROTATING);
    // No ack, no tick; an ack for an older tick does not count.
    Publish(channels::kObjectPose, Ack(TickUtime(k) - 1));
    Spin(0.05);
    ASSERT_EQ(states->size(), static_cast<size_t>(k + 1));
    Publish(channels::kObjectPose, Ack(TickUtime(k)));
    if (k < 6) {
      ASSERT_TRUE(SpinUntil([&] { return states->size() == static_cast<size_t>(k + 2); }));
    }
  }
  // Paused at the segment's end, even with its ack.
  Spin(0.1);
  ASSERT_EQ(states->size(), 7u);
  EXPECT_EQ(dut_->tick(), 6);
  // The next command is judged against the hand's clock (tick 6) and resumes.
  Publish(channels::kHandCommand, Command(2, hand_command_t::AXIS_NEG_X, TickUtime(6), 0.2));
  ASSERT_TRUE(SpinUntil([&] { return states->size() == 8; }));
  EXPECT_EQ(states->back().tick, 7);
  EXPECT_EQ(states->back().mode, hand_state_t::MODE_ROTATING);
  EXPECT_EQ(states->back().command_seq, 2);
  EXPECT_EQ(status_->CounterValue("lockstep_timeouts"), 0);
  EXPECT_EQ(status_->CounterValue("ticks"), 7);

  // A command stamped with the wall clock, not the hand's, is refused (dated in the hand's
  // future); the next tick shows it.
  Publish(channels::kObjectPose, Ack(TickUtime(7)));
  ASSERT_TRUE(SpinUntil([&] { return states->size() == 9; }));
  Publish(channels::kHandCommand,
          Command(3, hand_command_t::AXIS_NEG_Y, clock::WallClockUtime(), 0.2));
  Publish(channels::kObjectPose, Ack(TickUtime(8)));
  ASSERT_TRUE(SpinUntil([&] { return states->size() == 10; }));
  EXPECT_EQ(states->back().commands_refused, 1);
  EXPECT_NE(states->back().last_refusal.find("in the hand's future"), std::string::npos);
  EXPECT_EQ(states->back().command_seq, 2);
}

TEST_F(HandServiceLockstepTest, TimesOutWithAClearStatusWhenNobodyAcks) {
  auto states = Capture<hand_state_t>(channels::kHandState);
  auto status = Capture<aurora::service_status_t>(channels::kStatus);
  // Read before the service exists, so before it armed the timeout: the wait cannot be
  // shorter than 0.4 s (a loaded machine only makes it longer, which is not bounded here; the
  // counter says it was the timeout that moved it on).
  const double t0 = clock::MonotonicSeconds();
  Start(LockstepConfig(kExactSim, "0.4"));
  Publish(channels::kHandCommand, Command(1, hand_command_t::AXIS_POS_Z, kStartUtime, 1.0));
  ASSERT_TRUE(SpinUntil([&] { return !states->empty(); }));
  ASSERT_TRUE(SpinUntil([&] { return states->size() == 2; }, 10.0));
  const double waited_s = clock::MonotonicSeconds() - t0;
  EXPECT_GE(waited_s, 0.4);
  EXPECT_EQ(states->back().tick, 1);
  EXPECT_EQ(status_->CounterValue("lockstep_timeouts"), 1);
  status_->PublishNow();
  ASSERT_TRUE(SpinUntil([&] { return !status->empty(); }));
  const std::string& error = status->back().last_error;
  EXPECT_NE(error.find("lockstep: frame of tick 0 (utime 5000000) not consumed within 0.4 s"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("is the camera or the tracker running?"), std::string::npos) << error;
  EXPECT_EQ(status->back().state, aurora::service_status_t::STATE_DEGRADED);
  // It goes on, one tick per timeout; an ack brings back the pace of the pipeline.
  ASSERT_TRUE(SpinUntil([&] { return states->size() == 3; }, 10.0));
  EXPECT_EQ(status_->CounterValue("lockstep_timeouts"), 2);
  Publish(channels::kObjectPose, Ack(TickUtime(2)));
  ASSERT_TRUE(SpinUntil([&] { return states->size() == 4; }, 10.0));
  EXPECT_EQ(status_->CounterValue("lockstep_timeouts"), 2);  // the ack moved it, not a timeout
}

// One lockstep episode on a bus of its own: a stand-in for the camera + tracker acks every
// state at once, a stand-in planner sends the next command when a segment ends. Returns the
// encoded bytes of every hand state.
std::vector<std::vector<uint8_t>> LockstepEpisode(const std::string& config_text) {
  config::HandOptions options;
  const std::string config_path = std::string(AURORA_TEST_CONFIG_DIR) + "/inline.pbtxt";
  config::ParseConfigText(config_text, config_path, &options);
  lcm::LCM lcm("memq://");
  bus::Bus service_bus(&lcm, bus::BusOptions{"hand", 3600, 1000});
  bus::Bus probe(&lcm, bus::BusOptions{"probe", 3600, 1000});
  bus::EventLoop loop(&lcm);
  bus::StatusReporter status("hand", 1.0, &service_bus, &loop);
  HandService dut(options, bus::ServiceContext{config_path, &service_bus, &loop, &status});

  const int8_t schedule[] = {hand_command_t::AXIS_POS_Z, hand_command_t::AXIS_NEG_X,
                             hand_command_t::AXIS_NEG_Y, hand_command_t::AXIS_POS_Z};
  size_t next_command = 0;
  bool finished = false;
  std::vector<std::vector<uint8_t>> out;
  probe.Subscribe<hand_state_t>(channels::kHandState, [&](const hand_state_t& s) {
    out.push_back(testing::Encode(s));
    probe.Publish(channels::kObjectPose, Ack(s.utime));
    const bool ready = s.tick == 0 || s.segment_done;
    if (!ready) return;
    if (next_command == std::size(schedule)) {
      finished = true;
      return;
    }
    probe.Publish(channels::kHandCommand, Command(static_cast<int64_t>(next_command + 1),
                                                  schedule[next_command], s.utime, 0.5, "planner"));
    ++next_command;
  });
  loop.RunUntil([&] { return finished; }, 20.0);
  EXPECT_TRUE(finished);
  EXPECT_EQ(status.CounterValue("lockstep_timeouts"), 0);
  return out;
}

TEST(HandServiceLockstepDeterminismTest, TwoRunsGiveByteIdenticalStates) {
  // Slip on, strong enough to matter within 2 s.
  const std::string config = LockstepConfig(
      "sim { axis_wobble_deg: 5 rate_jitter: 0.2 drift_mm_per_s: 1 slip_rate_hz: 3 "
      "slip_rotation_deg: 4 slip_translation_mm: 2 }\n");
  const auto a = LockstepEpisode(config);
  const auto b = LockstepEpisode(config);
  // Tick 0 plus 4 segments of 15 ticks.
  ASSERT_EQ(a.size(), 61u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << "state " << i;
  // And slip made a difference against exact motion.
  const auto exact = LockstepEpisode(LockstepConfig());
  ASSERT_EQ(exact.size(), a.size());
  EXPECT_NE(exact.back(), a.back());
}

}  // namespace
}  // namespace aurora::hand
