#pragma once

#include <chrono>
#include <cstdint>

namespace aurora::clock {

// Wall-clock time in microseconds since the epoch (heartbeats, real-time rig time).
inline int64_t WallClockUtime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Monotonic (steady-clock) microseconds, for latencies between threads and processes of one
// host (the e-stop's, the hand's control ticks).
inline int64_t MonotonicUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Monotonic seconds, for rate limits and timers.
inline double MonotonicSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace aurora::clock
