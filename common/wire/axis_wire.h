#pragma once

#include <cstdint>

#include "aurora/hand_command_t.hpp"
#include "common/sim/hand_model.h"
#include "common/wire/wire_only.h"

namespace aurora::wire {

// sim::Axis is the core's name for a rotation axis; its values are the wire's AXIS_*.
static_assert(static_cast<int8_t>(sim::Axis::kStop) == aurora::hand_command_t::AXIS_STOP);
static_assert(static_cast<int8_t>(sim::Axis::kNegX) == aurora::hand_command_t::AXIS_NEG_X);
static_assert(static_cast<int8_t>(sim::Axis::kNegY) == aurora::hand_command_t::AXIS_NEG_Y);
static_assert(static_cast<int8_t>(sim::Axis::kPosZ) == aurora::hand_command_t::AXIS_POS_Z);

inline int8_t ToLcm(sim::Axis axis) { return static_cast<int8_t>(axis); }

}  // namespace aurora::wire
