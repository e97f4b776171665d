#pragma once

#include <string>

#include "common/wire/wire_only.h"

namespace aurora::bus {

// UDP multicast on the host only (ttl=0), with receive buffers for multi-MB frames.
inline constexpr const char* kDefaultLcmUrl =
    "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608";

// --lcm-url if given, else $AURORA_LCM_URL, else $LCM_DEFAULT_URL, else kDefaultLcmUrl.
std::string ChooseLcmUrl(const std::string& flag_value);

// What to do when lcm::LCM(url) is not good(): the commands that set up multicast.
std::string LcmSetupHint(const std::string& url);

}  // namespace aurora::bus
