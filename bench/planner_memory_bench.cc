// aurora bench planner_memory LOG: the planner's memory over back-to-back episodes. The fused
// clouds, poses and plan steps of a recorded session (e.g. the soak's log) go, event by event,
// through the shipped planner strategy (config/planner.pbtxt): at each recorded plan step the
// strategy plans on the latest cloud and pose, as the service does; at each episode START the
// free pages go back as the service gives them back. After each episode it prints the heap in
// use (mallinfo2), RSS at START and the episode's peak RSS (sampled after every plan), as many
// times through as --repeat says: a leak shows as the same episode needing more in a later
// pass; an episode's content as the same figure in every pass.
#include <algorithm>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "aurora/episode_control_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "aurora/plan_record_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "bench/bench_json.h"
#include "bench/memory_figures.h"
#include "common/bus/allocator_tuning.h"
#include "common/config/config_loader.h"
#include "common/config/rig_calibration.h"
#include "common/geometry/angles.h"
#include "common/wire/cloud_wire.h"
#include "common/wire/pose_wire.h"
#include "services/planner/core/strategy.h"
#include "tools/flags.h"

using aurora::bench::HeapNow;
using aurora::bench::RssMb;

int main(int argc, char** argv) {
  CLI::App app{"the planner's memory over the episodes of a recorded session"};
  std::string log_path;
  int repeat = 2;
  const std::string dir = AURORA_CONFIG_DIR_FOR_BENCH;
  app.add_option("log", log_path, "an lcm-logger log with AURORA_FUSED_CLOUD and AURORA_PLAN")
      ->required();
  app.add_option("--repeat", repeat, "times to go through the log")->check(CLI::PositiveNumber);
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;

  aurora::bus::KeepLargeBuffersInHeap();
  const auto options =
      aurora::config::LoadConfig<aurora::config::PlannerOptions>(dir + "/planner.pbtxt");
  auto strategy = aurora::planner::MakeStrategy(options.strategy(), options);
  aurora::planner::PlanningInput input;
  input.X_WC = aurora::config::LoadRig(dir + "/rig_calibration.pbtxt").X_WC;
  input.seed = options.seed();
  input.segment_rotation_rad =
      aurora::geometry::DegToRad(options.rotation_rate_deg_s() * options.segment_duration_s());
  std::string episode_id;
  bool in_episode = false;
  int episodes = 0, plans = 0;
  double start_rss = 0, peak_rss = 0;
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  aurora::bench::Json rows = aurora::bench::Json::array();
  std::printf("%4s %6s %8s %10s %14s %12s\n", "ep", "plans", "points", "in use MB", "RSS at START",
              "peak RSS");
  int plans_in_episode = 0;
  const auto end_episode = [&] {
    if (!in_episode || plans_in_episode == 0) return;
    ++episodes;
    const double in_use = HeapNow().in_use_mb;
    std::printf("%4d %6d %8zu %10.1f %14.1f %12.1f\n", episodes, plans_in_episode,
                input.points_O.size(), in_use, start_rss, peak_rss);
    rows.push_back({{"episode", episodes},
                    {"plans", plans_in_episode},
                    {"in_use_mb", aurora::bench::Round(in_use, 2)},
                    {"rss_at_start_mb", aurora::bench::Round(start_rss, 2)},
                    {"peak_rss_mb", aurora::bench::Round(peak_rss, 2)}});
  };
  for (int pass = 0; pass < repeat; ++pass) {
    lcm::LogFile log(log_path, "r");
    if (!log.good()) {
      std::fprintf(stderr, "aurora-bench-planner_memory: cannot read %s\n", log_path.c_str());
      return 1;
    }
    while (const lcm::LogEvent* e = log.readNextEvent()) {
      if (e->channel == "AURORA_EPISODE") {
        aurora::episode_control_t c;
        if (c.decode(e->data, 0, e->datalen) < 0) continue;
        if (c.command == aurora::episode_control_t::COMMAND_START && c.episode_id != episode_id) {
          end_episode();
          episode_id = c.episode_id;
          input.points_O.clear();
          input.view_dirs_O.clear();
          aurora::bus::ReturnFreeMemory();  // as the service does at a START
          in_episode = true;
          plans_in_episode = 0;
          start_rss = peak_rss = RssMb();
        }
      } else if (e->channel == "AURORA_FUSED_CLOUD") {
        aurora::point_cloud_t cloud;
        if (cloud.decode(e->data, 0, e->datalen) < 0) continue;
        input.points_O = aurora::wire::PointsFromLcm(cloud);
        input.view_dirs_O = aurora::wire::ViewDirsFromLcm(cloud);
      } else if (e->channel == "AURORA_OBJECT_POSE") {
        aurora::object_pose_t pose;
        if (pose.decode(e->data, 0, e->datalen) < 0) continue;
        X_CO = aurora::wire::FromLcm(pose.X_CO);
      } else if (e->channel == "AURORA_PLAN" && in_episode) {
        aurora::plan_record_t plan;
        if (plan.decode(e->data, 0, e->datalen) < 0 || input.points_O.empty()) continue;
        input.step = plan.step;
        input.X_WO = input.X_WC * X_CO;
        strategy->Plan(input);
        ++plans;
        ++plans_in_episode;
        peak_rss = std::max(peak_rss, RssMb());
      }
    }
    end_episode();
    in_episode = false;
    episode_id.clear();
  }
  if (rows.size() < 2 || repeat < 2) {
    std::fprintf(stderr,
                 "aurora-bench-planner_memory: needs --repeat >= 2 and episodes with plans\n");
    return 1;
  }
  const size_t per_pass = rows.size() / static_cast<size_t>(repeat);
  double worst_peak_pct = -1e9, worst_in_use_mb = 0;
  for (size_t k = 0; k < per_pass; ++k) {
    const auto& a = rows[k];
    const auto& b = rows[rows.size() - per_pass + k];
    worst_peak_pct = std::max(
        worst_peak_pct, 100.0 * (b["peak_rss_mb"].get<double>() - a["peak_rss_mb"].get<double>()) /
                            a["peak_rss_mb"].get<double>());
    worst_in_use_mb = std::max(
        worst_in_use_mb, std::abs(b["in_use_mb"].get<double>() - a["in_use_mb"].get<double>()));
  }
  double lo = 1e9, hi = 0;
  for (size_t k = 0; k < per_pass; ++k) {
    lo = std::min(lo, rows[k]["peak_rss_mb"].get<double>());
    hi = std::max(hi, rows[k]["peak_rss_mb"].get<double>());
  }
  std::printf(
      "%d plans; the same episode in the last pass against the first: peak RSS at most %+.2f %%, "
      "heap in use at most %.2f MB apart; the first pass's peaks span %.1f-%.1f MB\n",
      plans, worst_peak_pct, worst_in_use_mb, lo, hi);
  aurora::bench::PrintJsonLine(
      {{"bench", "planner_memory"},
       {"strategy", options.strategy()},
       {"episodes", episodes},
       {"passes", repeat},
       {"plans", plans},
       {"same_episode_peak_rss_max_growth_pct", aurora::bench::Round(worst_peak_pct, 2)},
       {"same_episode_in_use_max_diff_mb", aurora::bench::Round(worst_in_use_mb, 2)},
       {"first_pass_peak_rss_mb", {aurora::bench::Round(lo, 2), aurora::bench::Round(hi, 2)}},
       {"per_episode", rows}});
  return 0;
}
