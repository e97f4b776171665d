#pragma once

#include <cstdio>
#include <exception>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "common/bus/allocator_tuning.h"
#include "common/bus/bus.h"
#include "common/bus/event_loop.h"
#include "common/bus/lcm_url.h"
#include "common/bus/service_host.h"
#include "common/config/config_loader.h"
#include "common/wire/wire_only.h"

namespace aurora::bus {

struct ServiceMainSpec {
  const char* name;            // "camera"
  const char* summary;         // one line for --help
  const char* default_config;  // file name in the config folder, "camera.pbtxt"
};

struct ServiceArgs {
  std::string config_path;
  std::string lcm_url;
  bool help = false;
};

// Parses --help, --config FILE, --lcm-url URL (also --flag=value) with CLI11.
// @throws std::invalid_argument naming the flag that is wrong
ServiceArgs ParseServiceArgs(int argc, char** argv, const ServiceMainSpec& spec);
void PrintServiceUsage(const ServiceMainSpec& spec);
// The folder of the shipped configs: $AURORA_CONFIG_DIR, else the source tree's config/.
std::string DefaultConfigDir();

// The whole main of a service: flags, strict config, LCM, bus, loop, heartbeat, signals.
// Exit codes: 0 after a clean stop, 2 for bad usage or config, 1 when the bus cannot start.
template <class Service, class Options>
int ServiceMain(int argc, char** argv, const ServiceMainSpec& spec) {
  const std::string program = std::string("aurora-") + spec.name;
  ServiceArgs args;
  try {
    args = ParseServiceArgs(argc, argv, spec);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n(see --help)\n", program.c_str(), e.what());
    return 2;
  }
  if (args.help) {
    PrintServiceUsage(spec);
    return 0;
  }
  KeepLargeBuffersInHeap();
  Options options;
  try {
    config::LoadConfigFile(args.config_path, &options);
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "%s: bad config:\n%s\n", program.c_str(), e.what());
    return 2;
  }
  lcm::LCM lcm(args.lcm_url);
  if (!lcm.good()) {
    std::fprintf(stderr, "%s: cannot open the LCM bus '%s'.\n%s\n", program.c_str(),
                 args.lcm_url.c_str(), LcmSetupHint(args.lcm_url).c_str());
    return 1;
  }
  EventLoop loop(&lcm);
  try {
    ServiceHost<Service, Options> host(&lcm, &loop, spec.name, args.config_path, options);
    loop.StopOnSignals();
    std::fprintf(stderr, "%s: running on %s (config %s)\n", program.c_str(), args.lcm_url.c_str(),
                 args.config_path.c_str());
    host.status.PublishNow();
    loop.Run();
    host.status.SetStopping();
    host.status.PublishNow();
    std::fprintf(stderr, "%s: stopped\n", program.c_str());
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "%s: bad config:\n%s\n", program.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: fatal: %s\n", program.c_str(), e.what());
    return 1;
  }
  return 0;
}

}  // namespace aurora::bus
