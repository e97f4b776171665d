#include "common/bus/service_main.h"

#include <CLI/CLI.hpp>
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
  CLI::App app{spec.summary, std::string("aurora-") + spec.name};
  app.set_help_flag();  // --help is ours: PrintServiceUsage
  app.add_flag("-h,--help", args.help);
  app.add_option("--config", args.config_path);
  app.add_option("--lcm-url", url_flag);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(e.what());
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
