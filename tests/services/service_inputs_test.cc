// Hand, fusion and planner: each input channel is decoded, counted, and garbage on it is
// dropped and counted while the service keeps running.
#include <gtest/gtest.h>

#include "aurora/service_status_t.hpp"
#include "common/testing/service_fixture.h"
#include "services/fusion/fusion_service.h"
#include "services/hand/hand_service.h"
#include "services/planner/planner_service.h"

namespace aurora {
namespace {

std::vector<uint8_t> Garbage() { return std::vector<uint8_t>(333, 0x5A); }

class HandServiceTest : public testing::ServiceFixture<hand::HandService, config::HandOptions> {};

TEST_F(HandServiceTest, PublishesStateAtTheControlRateAndSurvivesGarbage) {
  auto states = Capture<aurora::hand_state_t>(channels::kHandState);
  Start("backend: SIM\ncontrol_rate_hz: 100\nsegment_duration_s: 6\n"
        "sim_scene_file: \"sim_scene.pbtxt\"\nclock: REAL_TIME\n");
  PublishBytes(channels::kHandCommand, Garbage());
  aurora::hand_command_t c{};  // utime 0: stale, refused
  c.seq = 1;
  c.axis = aurora::hand_command_t::AXIS_POS_Z;
  Publish(channels::kHandCommand, c);
  Spin(0.3);
  EXPECT_GE(states->size(), 20u);
  EXPECT_LE(states->size(), 32u);
  for (size_t i = 0; i < states->size(); ++i) EXPECT_EQ((*states)[i].seq, static_cast<int64_t>(i));
  EXPECT_EQ(states->back().mode, aurora::hand_state_t::MODE_IDLE);
  EXPECT_EQ(service_bus_.counters().decode_failures, 1);
  EXPECT_EQ(status_->CounterValue("commands_received"), 1);
  EXPECT_EQ(status_->CounterValue("refused_stale"), 1);
}

class FusionServiceTest
    : public testing::ServiceFixture<fusion::FusionService, config::FusionOptions> {};

TEST_F(FusionServiceTest, CountsKeyframesAndSurvivesGarbage) {
  Start("voxel_size_m: 0.002\n");
  PublishBytes(channels::kKeyframe, Garbage());
  Publish(channels::kKeyframe, aurora::keyframe_t{});
  ASSERT_TRUE(SpinUntil([&] { return service_bus_.counters().received == 2; }));
  EXPECT_EQ(service_bus_.counters().decode_failures, 1);
  EXPECT_EQ(status_->CounterValue("keyframes_received"), 1);
}

class PlannerServiceTest
    : public testing::ServiceFixture<planner::PlannerService, config::PlannerOptions> {};

TEST_F(PlannerServiceTest, CountsEveryInputAndSurvivesGarbageOnEach) {
  Start("strategy: \"ray-gpis\"\nbudget_s: 30\nsegment_duration_s: 6\n");
  for (const char* ch : {channels::kFusedCloud, channels::kHandState, channels::kEpisode}) {
    PublishBytes(ch, Garbage());
  }
  Publish(channels::kFusedCloud, aurora::point_cloud_t{});
  Publish(channels::kHandState, aurora::hand_state_t{});
  Publish(channels::kEpisode, aurora::episode_control_t{});
  ASSERT_TRUE(SpinUntil([&] { return service_bus_.counters().received == 6; }));
  EXPECT_EQ(service_bus_.counters().decode_failures, 3);
  EXPECT_EQ(status_->CounterValue("clouds_received"), 1);
  EXPECT_EQ(status_->CounterValue("hand_states_received"), 1);
  EXPECT_EQ(status_->CounterValue("episode_commands_received"), 1);
}

TEST_F(PlannerServiceTest, HeartbeatReportsTheDropsAsDegraded) {
  Start("strategy: \"ray-gpis\"\nbudget_s: 30\nsegment_duration_s: 6\n");
  auto status = Capture<aurora::service_status_t>(channels::kStatus);
  PublishBytes(channels::kEpisode, Garbage());
  ASSERT_TRUE(SpinUntil([&] { return !status->empty(); }, 3.0));
  EXPECT_EQ(status->back().state, aurora::service_status_t::STATE_DEGRADED);
  EXPECT_EQ(status->back().decode_failures, 1);
}

}  // namespace
}  // namespace aurora
