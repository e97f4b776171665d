#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "common/bus/bus.h"
#include "common/bus/event_loop.h"
#include "common/wire/wire_only.h"

namespace aurora::bus {

// Publishes the service's heartbeat (service_status_t on AURORA_STATUS) at a fixed rate:
// its state, uptime, the bus counters, the loop's timer errors and the service's own
// counters. Heartbeats are wall-clock traffic, not part of the data path.
class StatusReporter {
 public:
  StatusReporter(std::string service, double heartbeat_rate_hz, Bus* bus, EventLoop* loop);
  ~StatusReporter();

  // A named counter of the service's own, reported in every heartbeat. The reference is
  // stable for the reporter's lifetime.
  int64_t& Counter(const std::string& name) { return counters_[name]; }
  int64_t CounterValue(const std::string& name) const;

  // A service-level error (e.g. a bad input it refused); the state becomes DEGRADED.
  void ReportError(const std::string& error);
  void SetStopping() { stopping_ = true; }

  // Publishes one heartbeat now (also called by the timer).
  void PublishNow();

  const std::string& service() const { return service_; }

 private:
  std::string service_;
  Bus* bus_;
  EventLoop* loop_;
  EventLoop::TimerId timer_;
  double start_s_;
  bool stopping_ = false;
  std::string last_service_error_;
  std::map<std::string, int64_t> counters_;
};

}  // namespace aurora::bus
