#pragma once

#include <cstdint>
#include <string>

#include "aurora/hand_command_t.hpp"

namespace aurora::testing {

// A rotation command from `source`: `axis` (hand_command_t::AXIS_*) for
// `segment_duration_s` of the hand's clock (0: the hand's default), numbered `seq`, sent at
// `utime`.
inline aurora::hand_command_t RotationCommand(int64_t utime, int64_t seq, int8_t axis,
                                              double segment_duration_s,
                                              const std::string& source) {
  aurora::hand_command_t c{};
  c.utime = utime;
  c.seq = seq;
  c.source = source;
  c.axis = axis;
  c.segment_duration_s = segment_duration_s;
  return c;
}

// A rotation command as the planner sends it.
inline aurora::hand_command_t PlannerCommand(int64_t utime, int64_t seq, int8_t axis,
                                             double segment_duration_s) {
  return RotationCommand(utime, seq, axis, segment_duration_s, "planner");
}

}  // namespace aurora::testing
