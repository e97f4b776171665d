#include "common/bus/status_reporter.h"

#include <unistd.h>

#include "aurora/service_status_t.hpp"
#include "common/bus/channels.h"
#include "common/clock/clock.h"

namespace aurora::bus {
using clock::MonotonicSeconds;
using clock::WallClockUtime;

StatusReporter::StatusReporter(std::string service, double heartbeat_rate_hz, Bus* bus,
                               EventLoop* loop)
    : service_(std::move(service)), bus_(bus), loop_(loop), start_s_(MonotonicSeconds()) {
  timer_ = loop_->AddPeriodic(1.0 / heartbeat_rate_hz, [this] { PublishNow(); });
}

StatusReporter::~StatusReporter() { loop_->Cancel(timer_); }

int64_t StatusReporter::CounterValue(const std::string& name) const {
  auto it = counters_.find(name);
  return it == counters_.end() ? 0 : it->second;
}

void StatusReporter::ReportError(const std::string& error) { last_service_error_ = error; }

void StatusReporter::PublishNow() {
  const BusCounters& c = bus_->counters();
  aurora::service_status_t msg;
  msg.utime = WallClockUtime();
  msg.service = service_;
  msg.pid = static_cast<int32_t>(getpid());
  msg.uptime_s = MonotonicSeconds() - start_s_;
  msg.messages_received = c.received;
  msg.messages_published = c.published;
  msg.decode_failures = c.decode_failures;
  msg.handler_exceptions = c.handler_exceptions + loop_->timer_exceptions();

  // The most recent error from wherever it came.
  msg.last_error = last_service_error_;
  if (msg.last_error.empty()) msg.last_error = bus_->last_error();
  if (msg.last_error.empty()) msg.last_error = loop_->last_timer_error();

  const bool degraded = msg.decode_failures > 0 || msg.handler_exceptions > 0 ||
                        c.publish_failures > 0 || !last_service_error_.empty();
  msg.state = stopping_  ? aurora::service_status_t::STATE_STOPPING
              : degraded ? aurora::service_status_t::STATE_DEGRADED
                         : aurora::service_status_t::STATE_RUNNING;

  msg.num_counters = static_cast<int32_t>(counters_.size());
  for (const auto& [name, value] : counters_) {
    msg.counter_name.push_back(name);
    msg.counter_value.push_back(value);
  }
  bus_->Publish(channels::kStatus, msg);
}

}  // namespace aurora::bus
