// aurora-log-summary LOG: what a recorded session holds — messages and bytes per channel,
// the time span, and each service's last heartbeat (state, counters, last error).
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <string>

#include "aurora/service_status_t.hpp"
#include "common/bus/channels.h"
#include "tools/flags.h"

namespace {

struct ChannelStats {
  int64_t messages = 0;
  int64_t bytes = 0;
};

const char* StateName(int8_t s) {
  switch (s) {
    case aurora::service_status_t::STATE_STARTING:
      return "starting";
    case aurora::service_status_t::STATE_RUNNING:
      return "running";
    case aurora::service_status_t::STATE_DEGRADED:
      return "degraded";
    case aurora::service_status_t::STATE_STOPPING:
      return "stopped";
    case aurora::service_status_t::STATE_FAULT:
      return "fault";
    default:
      return "?";
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  CLI::App app{
      "What a recorded session holds: messages and bytes per channel, the time span, and "
      "each service's last heartbeat.",
      "aurora-log-summary"};
  app.add_option("LOG", path, "an lcm-logger log")->required();
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;
  lcm::LogFile log(path, "r");
  if (!log.good()) {
    std::fprintf(stderr, "aurora-log-summary: cannot read log '%s'\n", path.c_str());
    return 1;
  }
  std::map<std::string, ChannelStats> channels;
  std::map<std::string, aurora::service_status_t> last_status;
  int64_t first_us = -1, last_us = -1, undecodable_status = 0;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    if (first_us < 0) first_us = e->timestamp;
    last_us = e->timestamp;
    ChannelStats& s = channels[e->channel];
    ++s.messages;
    s.bytes += e->datalen;
    if (e->channel == aurora::channels::kStatus) {
      aurora::service_status_t status;
      if (status.decode(e->data, 0, e->datalen) == e->datalen) {
        last_status[status.service] = status;
      } else {
        ++undecodable_status;
      }
    }
  }
  const double span_s = first_us < 0 ? 0 : (last_us - first_us) / 1e6;
  std::printf("log %s: %.1f s\n\n%-22s %10s %12s %9s\n", path.c_str(), span_s, "channel",
              "messages", "MB", "rate Hz");
  for (const auto& [name, s] : channels) {
    std::printf("%-22s %10lld %12.2f %9.1f\n", name.c_str(), static_cast<long long>(s.messages),
                s.bytes / 1e6, span_s > 0 ? s.messages / span_s : 0.0);
  }
  std::printf("\n%-10s %-9s %9s %9s %8s %8s  %s\n", "service", "state", "received", "published",
              "dropped", "errors", "counters / last error");
  for (const auto& [name, s] : last_status) {
    std::string counters;
    for (int i = 0; i < s.num_counters; ++i) {
      counters += s.counter_name[i] + "=" + std::to_string(s.counter_value[i]) + " ";
    }
    std::printf(
        "%-10s %-9s %9lld %9lld %8lld %8lld  %s%s\n", name.c_str(), StateName(s.state),
        static_cast<long long>(s.messages_received), static_cast<long long>(s.messages_published),
        static_cast<long long>(s.decode_failures), static_cast<long long>(s.handler_exceptions),
        counters.c_str(), s.last_error.empty() ? "" : ("| " + s.last_error).c_str());
  }
  if (undecodable_status > 0) {
    std::printf("\n%lld undecodable status messages\n", static_cast<long long>(undecodable_status));
  }
  return 0;
}
