#pragma once

#include <string>

#include "common/bus/bus.h"
#include "common/bus/event_loop.h"
#include "common/bus/status_reporter.h"
#include "common/wire/wire_only.h"

namespace aurora::bus {

// What a service is constructed on: it registers its handlers and timers on `loop` and
// `bus` and returns; it never owns or runs the loop (DESIGN.md §2).
struct ServiceContext {
  std::string config_path;  // for resolving paths written in the config
  Bus* bus = nullptr;
  EventLoop* loop = nullptr;
  StatusReporter* status = nullptr;
};

}  // namespace aurora::bus
