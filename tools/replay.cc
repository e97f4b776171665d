// aurora-replay: replays a recorded run's camera and hand channels into fresh tracker, fusion
// and planner services and reports whether their plan decisions and fused clouds equal the
// recorded ones, message by message.
//
//   aurora-replay LOG --out DIR [--in-process] [--config-dir DIR] [--speed S]
//
// Default: fresh processes launched from procman/sim.pmd (script start-replay: the logger
// and the pipeline group) on a URL of the replay's own, fed by lcm-logplayer; the replay is
// recorded into DIR/run/session.lcmlog. --in-process: the same service classes on one
// memq:// bus, fed message by message by the project's own log reader. The services' configs
// are the ones recorded beside the log (LOG's folder/config, which aurora-launch writes) unless
// --config-dir names others. Writes DIR/replay.json; exit 0 when everything matched, 1 when
// something differs, 2 for refused input (missing or corrupt log, no configs, bad out dir).
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "aurora/service_status_t.hpp"
#include "common/bus/allocator_tuning.h"
#include "common/bus/bus.h"
#include "common/bus/channels.h"
#include "common/clock/clock.h"
#include "common/bus/event_loop.h"
#include "common/bus/service_host.h"
#include "common/config/config_loader.h"
#include "eval/episode_record.h"
#include "eval/report.h"
#include "services/fusion/fusion_service.h"
#include "services/planner/planner_service.h"
#include "services/tracker/tracker_service.h"
#include "tools/session_launcher.h"

namespace {

using aurora::eval::LogEvent;

int Usage(const char* why) {
  std::fprintf(stderr,
               "aurora-replay: %s\nusage: aurora-replay LOG --out DIR [--in-process] [--config-dir DIR] "
               "[--speed S]\n",
               why);
  return 2;
}

template <class Message>
bool Decode(const std::vector<uint8_t>& data, Message* out) {
  return aurora::bus::DecodeMessage(data.data(), static_cast<int>(data.size()), out).empty();
}

// What the pipeline produced: the messages compared.
struct Outputs {
  std::vector<aurora::plan_record_t> plans;
  std::vector<aurora::point_cloud_t> clouds;
  std::vector<aurora::mesh_t> meshes;
};

Outputs FromEvents(const std::vector<LogEvent>& events) {
  Outputs o;
  for (const LogEvent& e : events) {
    if (e.channel == aurora::channels::kPlan) {
      aurora::plan_record_t p;
      if (Decode(e.data, &p)) o.plans.push_back(p);
    } else if (e.channel == aurora::channels::kFusedCloud) {
      aurora::point_cloud_t c;
      if (Decode(e.data, &c)) o.clouds.push_back(c);
    } else if (e.channel == aurora::channels::kMesh) {
      aurora::mesh_t m;
      if (Decode(e.data, &m)) o.meshes.push_back(m);
    }
  }
  return o;
}

// The decision fields of a plan record (timings are wall-clock and left out).
std::string PlanDiff(const aurora::plan_record_t& a, const aurora::plan_record_t& b) {
  std::ostringstream d;
  if (a.utime != b.utime) d << "utime " << a.utime << " vs " << b.utime << "; ";
  if (a.step != b.step) d << "step " << a.step << " vs " << b.step << "; ";
  if (a.planner != b.planner) d << "planner " << a.planner << " vs " << b.planner << "; ";
  if (a.chosen_action != b.chosen_action) {
    d << "action " << aurora::eval::ActionName(a.chosen_action) << " vs "
      << aurora::eval::ActionName(b.chosen_action) << "; ";
  }
  if (a.action != b.action || a.score != b.score) d << "action scores differ; ";
  for (int k = 0; k < 3; ++k) {
    if (a.nbv_dir_O[k] != b.nbv_dir_O[k] || a.nbv_dir_W[k] != b.nbv_dir_W[k]) {
      d << "NBV direction differs; ";
      break;
    }
  }
  if (a.num_directions != b.num_directions || a.num_hits != b.num_hits || a.num_misses != b.num_misses ||
      a.num_interpolated != b.num_interpolated || a.u_q95 != b.u_q95 || a.u_mean != b.u_mean ||
      a.u_max != b.u_max || a.u_eta_max != b.u_eta_max) {
    d << "uncertainty statistics differ; ";
  }
  if (a.cloud_points != b.cloud_points) d << "cloud points " << a.cloud_points << " vs " << b.cloud_points << "; ";
  return d.str();
}

std::string CloudDiff(const aurora::point_cloud_t& a, const aurora::point_cloud_t& b) {
  std::ostringstream d;
  if (a.utime != b.utime) d << "utime " << a.utime << " vs " << b.utime << "; ";
  if (a.num_keyframes != b.num_keyframes) d << "keyframes " << a.num_keyframes << " vs " << b.num_keyframes << "; ";
  if (a.num_points != b.num_points) d << "points " << a.num_points << " vs " << b.num_points << "; ";
  else if (a.p_m != b.p_m) d << "point coordinates differ; ";
  if (a.view_dir != b.view_dir || a.normal != b.normal || a.rgb != b.rgb) d << "per-point attributes differ; ";
  return d.str();
}

std::string MeshDiff(const aurora::mesh_t& a, const aurora::mesh_t& b) {
  std::ostringstream d;
  if (a.vertex_m != b.vertex_m || a.triangle != b.triangle) d << "vertices or triangles differ; ";
  if (a.watertight != b.watertight) d << "watertight differs; ";
  return d.str();
}

struct Comparison {
  size_t recorded = 0, replayed = 0, equal = 0;
  std::string first_difference;
  bool same() const { return recorded == replayed && equal == recorded; }
  std::string Json() const {
    std::string why = first_difference;
    for (char& c : why) if (c == '"') c = '\'';
    return "{\"recorded\": " + std::to_string(recorded) + ", \"replayed\": " + std::to_string(replayed) +
           ", \"equal\": " + std::to_string(equal) + ", \"first_difference\": " +
           (why.empty() ? "null" : "\"" + why + "\"") + "}";
  }
};

template <class T, class Diff>
Comparison Compare(const std::vector<T>& recorded, const std::vector<T>& replayed, const char* what, Diff diff) {
  Comparison c;
  c.recorded = recorded.size();
  c.replayed = replayed.size();
  for (size_t i = 0; i < std::min(recorded.size(), replayed.size()); ++i) {
    const std::string d = diff(recorded[i], replayed[i]);
    if (d.empty()) {
      ++c.equal;
    } else if (c.first_difference.empty()) {
      c.first_difference = std::string(what) + " " + std::to_string(i) + ": " + d;
    }
  }
  if (c.first_difference.empty() && recorded.size() != replayed.size()) {
    c.first_difference = std::to_string(recorded.size()) + " " + what + "s recorded, " +
                         std::to_string(replayed.size()) + " replayed";
  }
  return c;
}

bool IsInput(const std::string& channel) {
  return channel == aurora::channels::kRgbd || channel == aurora::channels::kHandState;
}

// The project's own log reader drives the services on memq, message by message.
Outputs ReplayInProcess(const std::vector<LogEvent>& events, const std::string& config_dir) {
  using namespace aurora;
  lcm::LCM lcm("memq://");
  bus::EventLoop loop(&lcm);
  bus::Bus probe(&lcm, bus::BusOptions{"aurora-replay", 5, 1000});
  Outputs o;
  probe.Subscribe<aurora::plan_record_t>(channels::kPlan, [&](const aurora::plan_record_t& p) { o.plans.push_back(p); });
  probe.Subscribe<aurora::point_cloud_t>(channels::kFusedCloud,
                                         [&](const aurora::point_cloud_t& c) { o.clouds.push_back(c); });
  probe.Subscribe<aurora::mesh_t>(channels::kMesh, [&](const aurora::mesh_t& m) { o.meshes.push_back(m); });
  bus::ServiceHost<tracker::TrackerService, config::TrackerOptions> tracker(&lcm, &loop, "tracker",
                                                                           config_dir + "/tracker.pbtxt");
  bus::ServiceHost<fusion::FusionService, config::FusionOptions> fusion(&lcm, &loop, "fusion",
                                                                        config_dir + "/fusion.pbtxt");
  bus::ServiceHost<planner::PlannerService, config::PlannerOptions> plan(&lcm, &loop, "planner",
                                                                         config_dir + "/planner.pbtxt");
  auto drain = [&] {
    while (lcm.handleTimeout(0) > 0) {
    }
  };
  for (const LogEvent& e : events) {
    if (!IsInput(e.channel)) continue;
    lcm.publish(e.channel, e.data.data(), static_cast<unsigned int>(e.data.size()));
    drain();
  }
  drain();
  return o;
}

// Fresh processes fed by lcm-logplayer; returns what the replay's own recording holds.
Outputs ReplayMultiProcess(const std::string& log, const std::string& config_dir, const std::string& out,
                           double speed) {
  using namespace aurora;
  const std::string url = tools::PrivateLcmUrl();
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at " + url + " (is multicast set up? ./aurora setup)");
  bus::EventLoop loop(&lcm);
  bus::Bus probe(&lcm, bus::BusOptions{"aurora-replay", 5, 1000});
  std::set<std::string> up;
  int64_t clouds = 0;
  bool have_mesh = false;
  probe.Subscribe<aurora::service_status_t>(channels::kStatus,
                                            [&](const aurora::service_status_t& s) { up.insert(s.service); });
  probe.Subscribe<aurora::point_cloud_t>(channels::kFusedCloud, [&](const aurora::point_cloud_t&) { ++clouds; });
  probe.Subscribe<aurora::mesh_t>(channels::kMesh, [&](const aurora::mesh_t&) { have_mesh = true; });
  loop.AddPeriodic(0.1, [] {});
  tools::SessionLauncher session("start-replay", out, config_dir, url);
  const bool listening = loop.RunUntil(
      [&] { return (up.count("tracker") && up.count("fusion") && up.count("planner")) || !session.Running(); }, 60);
  if (!listening || !session.Running()) {
    session.Stop();
    throw std::runtime_error("the replay's services did not come up; see " + out + "/launcher.log and " + out +
                             "/run/*.log");
  }
  char speed_arg[32];
  std::snprintf(speed_arg, sizeof(speed_arg), "%g", speed);
  const pid_t player = fork();
  if (player == 0) {
    execlp("lcm-logplayer", "lcm-logplayer", ("--lcm-url=" + url).c_str(), "-s", speed_arg, "-e",
           "AURORA_RGBD|AURORA_HAND_STATE", log.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  loop.RunUntil([&] { return waitpid(player, &status, WNOHANG) == player; }, 7200);
  // The pipeline finishes what is queued: the last cloud, the planner's STOP and the mesh.
  int64_t seen = -1;
  double quiet_since = clock::MonotonicSeconds();
  loop.RunUntil(
      [&] {
        if (clouds != seen) {
          seen = clouds;
          quiet_since = clock::MonotonicSeconds();
        }
        return have_mesh || clock::MonotonicSeconds() - quiet_since > 5.0;
      },
      120);
  if (have_mesh) loop.RunFor(0.5);
  session.Stop();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error("lcm-logplayer failed (status " + std::to_string(status) + ")");
  }
  return FromEvents(eval::ReadLog(out + "/run/session.lcmlog"));
}

}  // namespace

int main(int argc, char** argv) {
  aurora::bus::KeepLargeBuffersInHeap();
  std::string log, out, config_dir;
  bool in_process = false;
  double speed = 1.0;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--out") out = value();
      else if (a == "--in-process") in_process = true;
      else if (a == "--config-dir") config_dir = value();
      else if (a == "--speed") speed = std::stod(value());
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown argument '" + a + "'");
      else if (log.empty()) log = a;
      else throw std::invalid_argument("one LOG only ('" + a + "' too)");
    }
  } catch (const std::exception& e) {
    return Usage(e.what());
  }
  if (log.empty()) return Usage("a LOG is required");
  if (out.empty()) return Usage("--out DIR is required");
  if (!(speed > 0)) return Usage("--speed must be > 0");
  // Refused before anything runs: the log (readable to its end), the configs, the out dir.
  std::vector<LogEvent> events;
  try {
    events = aurora::eval::ReadLog(log);
  } catch (const aurora::eval::LogError& e) {
    std::fprintf(stderr, "aurora-replay: %s\n", e.what());
    return 2;
  }
  size_t inputs = 0;
  for (const LogEvent& e : events) inputs += IsInput(e.channel);
  if (inputs == 0) {
    std::fprintf(stderr, "aurora-replay: %s: no %s or %s messages to replay\n", log.c_str(),
                 aurora::channels::kRgbd, aurora::channels::kHandState);
    return 2;
  }
  if (config_dir.empty()) config_dir = log.substr(0, log.find_last_of('/') + 1) + "config";
  for (const char* name : {"tracker.pbtxt", "fusion.pbtxt", "planner.pbtxt"}) {
    try {
      aurora::config::LoadConfigFileByHeader(config_dir + "/" + name);
    } catch (const aurora::config::ConfigError& e) {
      std::fprintf(stderr, "aurora-replay: the recorded run's configs: %s (give --config-dir)\n", e.what());
      return 2;
    }
  }
  mkdir(out.c_str(), 0755);
  if (access(out.c_str(), W_OK) != 0) {
    std::fprintf(stderr, "aurora-replay: cannot write to the out dir '%s'\n", out.c_str());
    return 2;
  }
  if (!in_process && aurora::tools::PathExists(out + "/run")) {
    std::fprintf(stderr, "aurora-replay: '%s/run' holds an earlier replay; choose another --out or remove it\n",
                 out.c_str());
    return 2;
  }
  const Outputs recorded = FromEvents(events);
  const double t0 = aurora::clock::MonotonicSeconds();
  Outputs replayed;
  try {
    replayed = in_process ? ReplayInProcess(events, config_dir)
                          : ReplayMultiProcess(log, config_dir, out, speed);
  } catch (const aurora::config::ConfigError& e) {
    std::fprintf(stderr, "aurora-replay: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aurora-replay: %s\n", e.what());
    return 1;
  }
  const double wall_s = aurora::clock::MonotonicSeconds() - t0;
  const Comparison plans = Compare(recorded.plans, replayed.plans, "plan", PlanDiff);
  const Comparison clouds = Compare(recorded.clouds, replayed.clouds, "cloud", CloudDiff);
  const Comparison meshes = Compare(recorded.meshes, replayed.meshes, "mesh", MeshDiff);
  const bool same = plans.same() && clouds.same() && meshes.same();
  {
    std::ofstream j(out + "/replay.json");
    j << "{\n  \"log\": \"" << log << "\",\n  \"mode\": \"" << (in_process ? "in-process" : "multi-process")
      << "\",\n  \"config_dir\": \"" << config_dir << "\",\n  \"inputs_replayed\": " << inputs
      << ",\n  \"plans\": " << plans.Json() << ",\n  \"clouds\": " << clouds.Json()
      << ",\n  \"meshes\": " << meshes.Json() << ",\n  \"identical\": " << (same ? "true" : "false")
      << ",\n  \"wall_s\": " << wall_s << "\n}\n";
    if (!j) {
      std::fprintf(stderr, "aurora-replay: cannot write %s/replay.json\n", out.c_str());
      return 1;
    }
  }
  std::printf("replay (%s) of %s: %zu inputs; plans %zu/%zu equal, clouds %zu/%zu equal, meshes %zu/%zu equal%s%s "
              "-> %s/replay.json\n",
              in_process ? "in-process" : "multi-process", log.c_str(), inputs, plans.equal, plans.recorded,
              clouds.equal, clouds.recorded, meshes.equal, meshes.recorded, same ? "" : "; first difference: ",
              same ? "" : (!plans.same() ? plans.first_difference : !clouds.same() ? clouds.first_difference
                                                                                   : meshes.first_difference)
                              .c_str(),
              out.c_str());
  return same ? 0 : 1;
}
