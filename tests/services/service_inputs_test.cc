// Hand and fusion: each input channel is decoded, counted, and garbage on it is
// dropped and counted while the service keeps running.
#include <gtest/gtest.h>

#include "aurora/service_status_t.hpp"
#include "common/testing/service_fixture.h"
#include "services/fusion/fusion_service.h"
#include "services/hand/hand_service.h"

namespace aurora {
namespace {

std::vector<uint8_t> Garbage() { return std::vector<uint8_t>(333, 0x5A); }

class HandServiceTest : public testing::ServiceFixture<hand::HandService, config::HandOptions> {};

TEST_F(HandServiceTest, PublishesStateAtTheControlRateAndSurvivesGarbage) {
  auto states = Capture<aurora::hand_state_t>(channels::kHandState);
  Start(
      "backend: SIM\ncontrol_rate_hz: 100\nsegment_duration_s: 6\n"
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

}  // namespace
}  // namespace aurora
