#include "common/bus/service_main.h"

#include <cstdlib>
#include <stdexcept>

namespace aurora::bus {

std::string DefaultConfigDir() {
  const char* dir = std::getenv("AURORA_CONFIG_DIR");
  if (dir != nullptr && *dir != '\0') return dir;
  return AURORA_SOURCE_CONFIG_DIR;
}

ServiceArgs ParseServiceArgs(int argc, char** argv, const ServiceMainSpec& spec) {
  ServiceArgs args;
  args.config_path = DefaultConfigDir() + "/" + spec.default_config;
  std::string url_flag;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    std::string value;
    bool has_value = false;
    const std::string::size_type eq = arg.find('=');
    if (arg.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      has_value = true;
    }
    auto take_value = [&]() {
      if (has_value) return value;
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return std::string(argv[++i]);
    };
    if (arg == "--help" || arg == "-h") {
      args.help = true;
    } else if (arg == "--config") {
      args.config_path = take_value();
    } else if (arg == "--lcm-url") {
      url_flag = take_value();
    } else {
      throw std::invalid_argument("unknown argument '" + std::string(argv[i]) + "'");
    }
  }
  args.lcm_url = ChooseLcmUrl(url_flag);
  return args;
}

void PrintServiceUsage(const ServiceMainSpec& spec) {
  std::printf(
      "aurora-%s: %s\n\n"
      "Usage: aurora-%s [--config FILE] [--lcm-url URL]\n\n"
      "  --config FILE   protobuf text config (default: %s/%s)\n"
      "  --lcm-url URL   LCM bus (default: $AURORA_LCM_URL, $LCM_DEFAULT_URL, or\n"
      "                  %s)\n"
      "  --help          this text\n\n"
      "Publishes its heartbeat on AURORA_STATUS; stops cleanly on SIGINT/SIGTERM.\n",
      spec.name, spec.summary, spec.name, DefaultConfigDir().c_str(), spec.default_config,
      kDefaultLcmUrl);
}

}  // namespace aurora::bus
