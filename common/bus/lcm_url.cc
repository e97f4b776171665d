#include "common/bus/lcm_url.h"

#include <cstdlib>

namespace aurora::bus {

std::string ChooseLcmUrl(const std::string& flag_value) {
  if (!flag_value.empty()) return flag_value;
  for (const char* var : {"AURORA_LCM_URL", "LCM_DEFAULT_URL"}) {
    const char* v = std::getenv(var);
    if (v != nullptr && *v != '\0') return v;
  }
  return kDefaultLcmUrl;
}

std::string LcmSetupHint(const std::string& url) {
  if (url.rfind("udpm://", 0) != 0) return "check the LCM URL '" + url + "'";
  return "LCM over UDP multicast needs a multicast route and large receive buffers. As root:\n"
         "  ip link set lo multicast on\n"
         "  ip route add 224.0.0.0/4 dev lo\n"
         "  sysctl -w net.core.rmem_max=8388608\n"
         "  sysctl -w net.core.rmem_default=8388608\n"
         "(./aurora setup does this when run as root.)";
}

}  // namespace aurora::bus
