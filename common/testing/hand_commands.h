#pragma once

#include <cstdint>

#include "aurora/hand_command_t.hpp"

namespace aurora::testing {

// A rotation command as the planner sends it: `axis` (hand_command_t::AXIS_*) for
// `segment_duration_s` of the hand's clock, numbered `seq`, sent at `utime`.
inline aurora::hand_command_t PlannerCommand(int64_t utime, int64_t seq, int8_t axis,
                                             double segment_duration_s) {
  aurora::hand_command_t c{};
  c.utime = utime;
  c.seq = seq;
  c.source = "planner";
  c.axis = axis;
  c.segment_duration_s = segment_duration_s;
  return c;
}

}  // namespace aurora::testing
