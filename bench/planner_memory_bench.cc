// aurora bench planner_memory LOG: the planner service's memory over back-to-back episodes.
// The messages a planner receives in a recorded session (e.g. the soak's log: hand states,
// tracker poses, fused clouds, episode controls, meshes) are published, in their order, on an
// in-process memq:// bus to the shipped PlannerService (config/planner.pbtxt): its handlers,
// its episode state with the pose and cloud histories it keeps, the strategy, its plan records
// and commands — everything the process does but the UDP socket. The recorded hand states
// execute the recorded commands, which are the ones this planner decides (the same data gives
// the same decisions), so its episodes go as they went. After each episode it prints the plans,
// the heap in use (mallinfo2) right after the episode's START (the service has dropped the
// last episode's state and given free pages back) and the episode's peak RSS (sampled after
// every message); the log goes through --repeat times, each pass with a new service (as a
// restarted process would start; the process's allocator and LCM stay): a leak shows as the
// same episode needing more in a later pass, an episode's content as the same figure in every
// pass.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <set>
#include <string>

#include "aurora/episode_control_t.hpp"
#include "aurora/plan_record_t.hpp"
#include "bench/bench_json.h"
#include "bench/memory_figures.h"
#include "common/bus/allocator_tuning.h"
#include "common/bus/bus.h"
#include "common/bus/channels.h"
#include "common/bus/event_loop.h"
#include "common/bus/service_context.h"
#include "common/bus/status_reporter.h"
#include "common/config/config_loader.h"
#include "services/planner/planner_service.h"
#include "tools/flags.h"

using aurora::bench::HeapNow;
using aurora::bench::RssMb;
namespace channels = aurora::channels;

namespace {

// What a planner subscribes to; the rest of the log (its own plans and commands, fusion's
// status, keyframes) is not its input.
bool IsPlannerInput(const std::string& channel) {
  return channel == channels::kHandState || channel == channels::kObjectPose ||
         channel == channels::kFusedCloud || channel == channels::kEpisode ||
         channel == channels::kMesh;
}

struct EpisodeRow {
  int plans = 0;
  double in_use_at_start_mb = 0;
  double rss_at_start_mb = 0;
  double peak_rss_mb = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"the planner service's memory over the episodes of a recorded session"};
  std::string log_path;
  int repeat = 2;
  const std::string dir = AURORA_CONFIG_DIR_FOR_BENCH;
  app.add_option("log", log_path,
                 "an lcm-logger log with the planner's inputs (AURORA_HAND_STATE, "
                 "AURORA_OBJECT_POSE, AURORA_FUSED_CLOUD, AURORA_EPISODE)")
      ->required();
  app.add_option("--repeat", repeat, "times to go through the log")->check(CLI::PositiveNumber);
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;

  aurora::bus::KeepLargeBuffersInHeap();  // as ServiceMain does
  const std::string config_path = dir + "/planner.pbtxt";
  auto options = aurora::config::LoadConfig<aurora::config::PlannerOptions>(config_path);
  options.set_episodes(1);  // the recording's STARTs start the episodes, not the planner

  std::vector<std::vector<EpisodeRow>> passes;
  int recorded_plans = 0;
  std::printf("%4s %4s %6s %16s %14s %10s\n", "pass", "ep", "plans", "in use at START",
              "RSS at START", "peak RSS");
  for (int pass = 0; pass < repeat; ++pass) {
    lcm::LogFile log(log_path, "r");
    if (!log.good()) {
      std::fprintf(stderr, "aurora-bench-planner_memory: cannot read %s\n", log_path.c_str());
      return 1;
    }
    // A fresh bus, loop and service each pass, as a restarted process has (a service never
    // unsubscribes: its bus and loop end with it); the allocator is what stays.
    lcm::LCM lcm("memq://");
    if (!lcm.good()) {
      std::fprintf(stderr, "aurora-bench-planner_memory: no memq:// LCM\n");
      return 1;
    }
    aurora::bus::Bus service_bus(&lcm, aurora::bus::BusOptions{"planner", 5, 100000});
    aurora::bus::Bus replay_bus(&lcm, aurora::bus::BusOptions{"replay", 5, 100000});
    aurora::bus::EventLoop loop(&lcm);
    aurora::bus::StatusReporter status("planner", 1.0, &service_bus, &loop);
    int plans_seen = 0;
    replay_bus.Subscribe<aurora::plan_record_t>(
        channels::kPlan, [&](const aurora::plan_record_t&) { ++plans_seen; });
    auto service = std::make_unique<aurora::planner::PlannerService>(
        options, aurora::bus::ServiceContext{config_path, &service_bus, &loop, &status});
    std::vector<EpisodeRow> rows;  // one per episode START
    std::set<std::string> started;
    int plans_at_start = 0;
    const auto close_episode = [&] {
      if (rows.empty()) return;
      EpisodeRow& r = rows.back();
      r.plans = plans_seen - plans_at_start;
      std::printf("%4d %4zu %6d %16.2f %14.1f %10.1f\n", pass + 1, rows.size(), r.plans,
                  r.in_use_at_start_mb, r.rss_at_start_mb, r.peak_rss_mb);
    };
    while (const lcm::LogEvent* e = log.readNextEvent()) {
      // The recording's plans within its episodes, to compare with this planner's.
      if (pass == 0 && e->channel == channels::kPlan && !rows.empty()) ++recorded_plans;
      if (!IsPlannerInput(e->channel)) continue;
      bool new_episode = false;
      if (e->channel == channels::kEpisode) {
        aurora::episode_control_t c;
        new_episode = c.decode(e->data, 0, e->datalen) >= 0 &&
                      c.command == aurora::episode_control_t::COMMAND_START &&
                      started.insert(c.episode_id).second;
        if (new_episode) close_episode();
      }
      replay_bus.PublishRaw(e->channel, e->data, e->datalen);
      loop.RunFor(1e-6);  // one wake: the message is in memq's queue, so no wait
      const double rss = RssMb();
      if (new_episode) {
        plans_at_start = plans_seen;
        rows.push_back({0, HeapNow().in_use_mb, rss, rss});
      } else if (!rows.empty()) {
        rows.back().peak_rss_mb = std::max(rows.back().peak_rss_mb, rss);
      }
    }
    close_episode();
    passes.push_back(std::move(rows));
  }
  const auto& first = passes.front();
  const auto& last = passes.back();
  if (repeat < 2 || first.size() < 3 || first.size() != last.size()) {
    std::fprintf(
        stderr,
        "aurora-bench-planner_memory: needs --repeat >= 2 and a log with 3 or more episode "
        "STARTs (%zu episodes in the first pass, %zu in the last)\n",
        first.size(), last.size());
    return 1;
  }
  // Per pass, the means over its episodes from the 2nd (the first starts on a fresh service).
  struct PassMeans {
    int plans = 0;
    double peak_rss_mb = 0, rss_at_start_mb = 0, in_use_at_start_mb = 0;
  };
  std::vector<PassMeans> means;
  aurora::bench::Json per_pass = aurora::bench::Json::array();
  std::printf("%4s %6s %16s %16s %20s\n", "pass", "plans", "mean peak RSS", "mean RSS at START",
              "mean in use at START");
  for (size_t p = 0; p < passes.size(); ++p) {
    PassMeans m;
    const double n = static_cast<double>(passes[p].size() - 1);
    for (size_t k = 0; k < passes[p].size(); ++k) {
      m.plans += passes[p][k].plans;
      if (k == 0) continue;
      m.peak_rss_mb += passes[p][k].peak_rss_mb / n;
      m.rss_at_start_mb += passes[p][k].rss_at_start_mb / n;
      m.in_use_at_start_mb += passes[p][k].in_use_at_start_mb / n;
    }
    std::printf("%4zu %6d %16.2f %16.2f %20.3f\n", p + 1, m.plans, m.peak_rss_mb, m.rss_at_start_mb,
                m.in_use_at_start_mb);
    per_pass.push_back(
        {{"plans", m.plans},
         {"mean_peak_rss_mb", aurora::bench::Round(m.peak_rss_mb, 2)},
         {"mean_rss_at_start_mb", aurora::bench::Round(m.rss_at_start_mb, 2)},
         {"mean_in_use_at_start_mb", aurora::bench::Round(m.in_use_at_start_mb, 3)}});
    means.push_back(m);
  }
  // The same episode in the last pass against the first: the spread an episode's peak has.
  double worst_peak_pct = -1e9, best_peak_pct = 1e9;
  for (size_t k = 1; k < first.size(); ++k) {
    const double pct = 100.0 * (last[k].peak_rss_mb - first[k].peak_rss_mb) / first[k].peak_rss_mb;
    worst_peak_pct = std::max(worst_peak_pct, pct);
    best_peak_pct = std::min(best_peak_pct, pct);
  }
  const auto pct = [](double a, double b) { return 100.0 * (b - a) / a; };
  const PassMeans& a = means.front();
  const PassMeans& b = means.back();
  std::printf(
      "%zu episodes a pass; plans %d recorded in them, %d in each pass: %s. Last pass against the "
      "first: mean peak RSS %+.2f %%, mean RSS at START %+.2f %%, mean heap in use at START %+.3f "
      "MB; one episode's peak in the last pass against the first: %+.2f to %+.2f %%\n",
      first.size(), recorded_plans, a.plans,
      std::all_of(means.begin(), means.end(),
                  [&](const PassMeans& m) { return m.plans == recorded_plans; })
          ? "the same in every pass"
          : "NOT the same in every pass",
      pct(a.peak_rss_mb, b.peak_rss_mb), pct(a.rss_at_start_mb, b.rss_at_start_mb),
      b.in_use_at_start_mb - a.in_use_at_start_mb, best_peak_pct, worst_peak_pct);
  aurora::bench::PrintJsonLine(
      {{"bench", "planner_memory"},
       {"strategy", options.strategy()},
       {"episodes_per_pass", first.size()},
       {"passes", repeat},
       {"recorded_plans", recorded_plans},
       {"mean_peak_rss_growth_pct", aurora::bench::Round(pct(a.peak_rss_mb, b.peak_rss_mb), 2)},
       {"mean_rss_at_start_growth_pct",
        aurora::bench::Round(pct(a.rss_at_start_mb, b.rss_at_start_mb), 2)},
       {"mean_in_use_at_start_growth_mb",
        aurora::bench::Round(b.in_use_at_start_mb - a.in_use_at_start_mb, 3)},
       {"same_episode_peak_rss_pct",
        {aurora::bench::Round(best_peak_pct, 2), aurora::bench::Round(worst_peak_pct, 2)}},
       {"per_pass", per_pass}});
  return 0;
}
