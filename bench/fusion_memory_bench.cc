// aurora bench fusion_memory LOG: fusion's memory over back-to-back episodes. The keyframes
// and episode controls of a recorded session (e.g. the soak's log) go, event by event, through
// the fusion service's own steps (wire decode, integrate, the cloud message, the final mesh at
// STOP, the free pages returned at START) as many times as --repeat says, with the allocator
// tuned as every service main tunes it. After each episode's mesh it prints the heap in use
// (mallinfo2), the heap's size and the process RSS: a leak shows as in-use growing episode after
// episode; an allocator's high water as RSS growing while in-use does not.
#include <algorithm>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "aurora/episode_control_t.hpp"
#include "aurora/keyframe_t.hpp"
#include "bench/bench_json.h"
#include "bench/memory_figures.h"
#include "common/bus/allocator_tuning.h"
#include "common/config/config_loader.h"
#include "common/image/image.h"
#include "services/fusion/core/fusion.h"
#include "services/fusion/core/mesh_extraction.h"
#include "services/fusion/fusion_service.h"
#include "tools/flags.h"

using aurora::bench::HeapNow;
using aurora::bench::RssMb;

int main(int argc, char** argv) {
  CLI::App app{"fusion's memory over the episodes of a recorded session"};
  std::string log_path;
  int repeat = 2;
  std::string config = std::string(AURORA_CONFIG_DIR_FOR_BENCH) + "/fusion.pbtxt";
  app.add_option("log", log_path, "an lcm-logger log with AURORA_KEYFRAME and AURORA_EPISODE")
      ->required();
  app.add_option("--repeat", repeat, "times to go through the log")->check(CLI::PositiveNumber);
  app.add_option("--config", config, "fusion options (.pbtxt)");
  bool keep_free = false;
  app.add_flag("--keep-free-memory", keep_free,
               "do not return the heap's free pages at a START (the service before it did)");
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;

  aurora::bus::KeepLargeBuffersInHeap();
  const auto options = aurora::config::LoadConfig<aurora::config::FusionOptions>(config);
  aurora::fusion::Fusion fusion(options);
  std::string episode_id;
  bool meshed = true;
  int episodes = 0;
  double start_rss = 0;
  aurora::mesh_t last_mesh;  // kept as the service keeps it until the next START
  std::vector<uint8_t> wire;
  aurora::bench::Json rows = aurora::bench::Json::array();
  std::printf("%4s %8s %8s %10s %10s %14s %12s\n", "ep", "frames", "points", "in use MB",
              "arena MB", "mmapped MB", "RSS MB");
  for (int pass = 0; pass < repeat; ++pass) {
    lcm::LogFile log(log_path, "r");
    if (!log.good()) {
      std::fprintf(stderr, "aurora-bench-fusion_memory: cannot read %s\n", log_path.c_str());
      return 1;
    }
    while (const lcm::LogEvent* e = log.readNextEvent()) {
      if (e->channel == "AURORA_EPISODE") {
        aurora::episode_control_t c;
        if (c.decode(e->data, 0, e->datalen) < 0) continue;
        if (c.command == aurora::episode_control_t::COMMAND_START && c.episode_id != episode_id) {
          episode_id = c.episode_id;
          fusion.Reset();
          last_mesh = aurora::mesh_t();
          meshed = false;
          if (!keep_free) aurora::bus::ReturnFreeMemory();  // as the service does
          start_rss = RssMb();
        } else if (c.command == aurora::episode_control_t::COMMAND_STOP && !meshed &&
                   fusion.keyframes() > 0) {
          meshed = true;
          const aurora::fusion::MeshResult mesh = aurora::fusion::ExtractMesh(
              fusion.Cloud(), fusion.kept_keyframes(), options.meshing());
          last_mesh = aurora::fusion::ToLcm(mesh, e->timestamp);
          ++episodes;
          const aurora::bench::Heap heap = HeapNow();
          const double rss = RssMb();
          std::printf("%4d %8d %8zu %10.1f %10.1f %14.1f %12.1f\n", episodes, fusion.keyframes(),
                      fusion.size(), heap.in_use_mb, heap.arena_mb, start_rss, rss);
          rows.push_back({{"episode", episodes},
                          {"keyframes", fusion.keyframes()},
                          {"in_use_mb", heap.in_use_mb},
                          {"arena_mb", heap.arena_mb},
                          {"rss_at_start_mb", start_rss},
                          {"rss_mb", rss}});
        }
      } else if (e->channel == "AURORA_KEYFRAME") {
        aurora::keyframe_t msg;
        if (msg.decode(e->data, 0, e->datalen) < 0) continue;
        try {
          fusion.Integrate(aurora::fusion::FromLcm(msg));
        } catch (const aurora::image::ImageError& error) {
          std::fprintf(stderr, "keyframe refused, as the service refuses it: %s\n", error.what());
          continue;
        }
        const aurora::point_cloud_t cloud =
            aurora::fusion::ToLcm(fusion.Cloud(), msg.utime, 0, fusion.keyframes(), 0, 0);
        wire.resize(static_cast<size_t>(cloud.getEncodedSize()));
        cloud.encode(wire.data(), 0, static_cast<int>(wire.size()));
      }
    }
  }
  if (rows.size() < 2) {
    std::fprintf(stderr, "aurora-bench-fusion_memory: %s has fewer than 2 episodes with a mesh\n",
                 log_path.c_str());
    return 1;
  }
  const auto growth = [&](const char* key) {
    const double first = rows.front()[key].get<double>(), last = rows.back()[key].get<double>();
    return aurora::bench::Round(100.0 * (last - first) / first, 2);
  };
  // The same episode in the last pass against the first: what a session accumulates, apart
  // from what each episode needs (max over the episodes of the log).
  const size_t per_pass = rows.size() / static_cast<size_t>(repeat);
  double worst_repeat_pct = 0;
  for (size_t e = 0; e < per_pass && repeat > 1; ++e) {
    const double first = rows[e]["rss_mb"].get<double>();
    const double last = rows[rows.size() - per_pass + e]["rss_mb"].get<double>();
    worst_repeat_pct = std::max(worst_repeat_pct, 100.0 * (last - first) / first);
  }
  std::printf(
      "first episode -> last: in use at the end %+.2f %%, RSS at START %+.2f %%, RSS at the end "
      "%+.2f %%; the same episode in the last pass against the first: RSS at most %+.2f %%\n",
      growth("in_use_mb"), growth("rss_at_start_mb"), growth("rss_mb"), worst_repeat_pct);
  for (auto& row : rows) {
    for (const char* key : {"in_use_mb", "arena_mb", "rss_at_start_mb", "rss_mb"}) {
      row[key] = aurora::bench::Round(row[key].get<double>(), 2);
    }
  }
  aurora::bench::PrintJsonLine(
      {{"bench", "fusion_memory"},
       {"episodes", episodes},
       {"passes", repeat},
       {"in_use_growth_pct", growth("in_use_mb")},
       {"rss_at_start_growth_pct", growth("rss_at_start_mb")},
       {"rss_growth_pct", growth("rss_mb")},
       {"rss_same_episode_max_growth_pct", aurora::bench::Round(worst_repeat_pct, 2)},
       {"free_memory_returned_at_start", !keep_free},
       {"per_episode", rows}});
  return 0;
}
