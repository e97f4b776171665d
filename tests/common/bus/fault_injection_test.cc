#include "common/bus/fault_injection.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <lcm/lcm-cpp.hpp>
#include <random>
#include <stdexcept>
#include <string>

#include "aurora/hand_command_t.hpp"
#include "common/bus/bus.h"
#include "common/bus/event_loop.h"

namespace aurora::bus {
namespace {

TEST(FaultSpecTest, ParsesEveryFaultAndRefusesWhatIsWrongByName) {
  const FaultSpec s = ParseFaultSpec("drop=0.1,duplicate=0.02,reorder=0.03,seed=7");
  EXPECT_DOUBLE_EQ(s.drop, 0.1);
  EXPECT_DOUBLE_EQ(s.duplicate, 0.02);
  EXPECT_DOUBLE_EQ(s.reorder, 0.03);
  EXPECT_EQ(s.seed, 7u);
  EXPECT_TRUE(s.any());
  EXPECT_FALSE(ParseFaultSpec("").any());
  EXPECT_THAT([] { ParseFaultSpec("drop=2"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::HasSubstr("drop must be a probability")));
  EXPECT_THAT([] { ParseFaultSpec("loss=0.1"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::HasSubstr("unknown fault 'loss'")));
  EXPECT_THAT([] { ParseFaultSpec("drop=x"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::HasSubstr("'drop=x' is not NAME=NUMBER")));
}

TEST(FaultInjectorTest, DropsDuplicatesAndReordersAtTheConfiguredRatesSeeded) {
  FaultSpec spec;
  spec.drop = 0.1;
  spec.duplicate = 0.05;
  spec.reorder = 0.05;
  spec.seed = 3;
  FaultInjector a(spec, "svc"), b(spec, "svc");
  const int n = 20000;
  int sent = 0;
  std::string order_a, order_b;
  for (int i = 0; i < n; ++i) {
    const uint8_t byte = static_cast<uint8_t>(i);
    const auto out_a = a.Apply("C", &byte, 1);
    const auto out_b = b.Apply("C", &byte, 1);
    sent += static_cast<int>(out_a.size());
    for (const auto& m : out_a) order_a += static_cast<char>(m.bytes[0]);
    for (const auto& m : out_b) order_b += static_cast<char>(m.bytes[0]);
  }
  EXPECT_EQ(order_a, order_b);  // the same seed and salt: the same faults
  EXPECT_NEAR(a.dropped() / double(n), 0.1, 0.01);
  EXPECT_NEAR(a.duplicated() / double(n), 0.05 * 0.9, 0.01);
  EXPECT_GT(a.reordered(), 0);
  // Every message not dropped goes out (twice when duplicated); one may still be held back.
  const int64_t expected = n - a.dropped() + a.duplicated();
  EXPECT_TRUE(sent == expected || sent == expected - 1) << sent << " vs " << expected;
  FaultInjector other(spec, "another service");
  std::string order_c;
  for (int i = 0; i < n; ++i) {
    const uint8_t byte = static_cast<uint8_t>(i);
    for (const auto& m : other.Apply("C", &byte, 1)) order_c += static_cast<char>(m.bytes[0]);
  }
  EXPECT_NE(order_a, order_c);  // each process its own stream
}

// The k-th publication on a channel meets the same fault whatever else the process
// publishes in between (a keyframe's fate must not depend on how many poses went before it).
TEST(FaultInjectorTest, EachChannelMeetsTheSameFaultsHoweverTheChannelsInterleave) {
  FaultSpec spec;
  spec.drop = 0.1;
  spec.seed = 5;
  FaultInjector alone(spec, "tracker"), mixed(spec, "tracker");
  std::mt19937 interleave(11);
  std::vector<bool> kept_alone, kept_mixed;
  for (int i = 0; i < 2000; ++i) {
    const uint8_t byte = static_cast<uint8_t>(i);
    kept_alone.push_back(!alone.Apply("KEYFRAME", &byte, 1).empty());
    for (int k = static_cast<int>(interleave() % 5); k > 0; --k) mixed.Apply("POSE", &byte, 1);
    kept_mixed.push_back(!mixed.Apply("KEYFRAME", &byte, 1).empty());
  }
  EXPECT_EQ(kept_alone, kept_mixed);
  EXPECT_GT(mixed.dropped(), alone.dropped());  // the poses were dropped too
  const long lost = std::count(kept_alone.begin(), kept_alone.end(), false);
  EXPECT_NEAR(lost / 2000.0, 0.1, 0.02);
}

TEST(FaultInjectorTest, ABusWithFaultsDropsOnPublishAndCountsIt) {
  lcm::LCM lcm("memq://");
  BusOptions options{"test", 3600, 1000};
  options.faults.drop = 0.5;
  Bus bus(&lcm, options);
  int received = 0;
  bus.Subscribe<aurora::hand_command_t>("CMD", [&](const aurora::hand_command_t&) { ++received; });
  EventLoop loop(&lcm);
  aurora::hand_command_t c{};
  c.source = "t";
  for (int i = 0; i < 400; ++i) ASSERT_TRUE(bus.Publish("CMD", c));
  loop.RunFor(0.2);
  EXPECT_EQ(received + bus.counters().injected_drops, 400);
  EXPECT_GT(bus.counters().injected_drops, 150);
  EXPECT_LT(bus.counters().injected_drops, 250);
}

}  // namespace
}  // namespace aurora::bus
