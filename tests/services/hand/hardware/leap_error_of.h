#pragma once

#include <exception>
#include <string>

#include "services/hand/core/leap_hand_backend.h"

namespace aurora::hand {

// What constructing the LEAP backend with `o` throws ("" when it starts).
inline std::string LeapErrorOf(const config::HandOptions& o) {
  try {
    LeapHandBackend b(o, "hand_leap_test.pbtxt");
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace aurora::hand
