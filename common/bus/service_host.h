#pragma once

#include <lcm/lcm-cpp.hpp>
#include <string>

#include "common/bus/bus.h"
#include "common/bus/event_loop.h"
#include "common/bus/service_context.h"
#include "common/bus/status_reporter.h"
#include "common/config/config_loader.h"
#include "common/wire/wire_only.h"

namespace aurora::bus {

// One service hosted in-process on a given LCM instance and loop, with its own Bus (so its
// counters are its own) and heartbeat, configured from a config file: what a main does for a
// process, for several services sharing one memq:// bus and one thread (DESIGN.md §2).
// @throws config::ConfigError for a bad config.
template <class Service, class Options>
struct ServiceHost {
  ServiceHost(lcm::LCM* lcm, EventLoop* loop, const std::string& name,
              const std::string& config_path)
      : ServiceHost(lcm, loop, name, config_path, config::LoadConfig<Options>(config_path)) {}

  ServiceHost(lcm::LCM* lcm, EventLoop* loop, const std::string& name,
              const std::string& config_path, const Options& options)
      : bus(lcm, BusOptions{name, options.service().decode_error_log_interval_s(),
                            options.service().subscription_queue_capacity()}),
        status(name, options.service().heartbeat_rate_hz(), &bus, loop),
        service(options, ServiceContext{config_path, &bus, loop, &status}) {}

  Bus bus;
  StatusReporter status;
  Service service;
};

}  // namespace aurora::bus
