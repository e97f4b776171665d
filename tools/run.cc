// aurora-run: one closed-loop episode (camera -> tracker -> fusion -> planner -> hand), written
// up.
//
//   aurora-run --object NAME|PATH [--object-size-m S] [--planner P] [--seed N] [--budget-s 30]
//              [--true-poses] [--in-process] --out DIR
//
// Default: every service a process of its own over LCM (UDP multicast on loopback, a URL of
// the run's own), launched from procman/sim.pmd by procman/aurora-launch with the episode's
// lockstep configs, recorded by lcm-logger into DIR/run/session.lcmlog; the report is
// computed from that log. --in-process: the same service classes on one memq:// bus in one
// thread. Both write DIR/report.json, DIR/report.md, DIR/fused.ply, DIR/mesh.ply, and the
// figures DIR/f5.png, DIR/q95.png, DIR/mesh.png.
//
//   aurora-run --from-log LOG --out DIR
//
// writes the same report for a recorded session (e.g. ./aurora demo's), with the object and
// the planner from the configs recorded beside the log (LOG's folder/config).
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "common/bus/allocator_tuning.h"
#include "common/bus/bus.h"
#include "common/bus/channels.h"
#include "common/clock/clock.h"
#include "common/bus/event_loop.h"
#include "common/config/config_loader.h"
#include "common/proto/sim_scene.pb.h"
#include "common/sim/sim_scene.h"
#include "services/camera/proto/camera_options.pb.h"
#include "services/planner/proto/planner_options.pb.h"
#include "eval/episode_runner.h"
#include "eval/report.h"
#include "services/planner/core/strategy.h"
#include "tools/session_launcher.h"

namespace {

int Usage(const char* why) {
  std::fprintf(stderr,
               "aurora-run: %s\nusage: aurora-run --object NAME|PATH [--object-size-m S] "
               "[--planner P] [--seed N] [--budget-s 30] [--true-poses] [--in-process [--rollouts]] --out DIR\n"
               "       aurora-run --from-log LOG --out DIR\n",
               why);
  return 2;
}

// The multi-process episode: returns the record read back from the session's log.
aurora::eval::EpisodeRecord RunMultiProcess(const std::string& out,
                                            double wall_limit_s, std::string* log) {
  using namespace aurora;
  const std::string config_dir = out + "/config";
  const std::string url = tools::PrivateLcmUrl();
  const double t0 = clock::MonotonicSeconds();
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at " + url + " (is multicast set up? ./aurora setup)");
  bus::EventLoop loop(&lcm);
  bus::Bus probe(&lcm, bus::BusOptions{"aurora-run", 5, 1000});
  bool have_mesh = false;
  probe.Subscribe<aurora::mesh_t>(channels::kMesh, [&](const aurora::mesh_t&) { have_mesh = true; });
  probe.Subscribe<aurora::plan_record_t>(channels::kPlan, [&](const aurora::plan_record_t& p) {
    std::printf("  plan step %d: %s (%.1f ms)\n", p.step, eval::ActionName(p.chosen_action), p.total_ms);
    std::fflush(stdout);
  });
  tools::SessionLauncher session("start-sim", out, config_dir, url);
  loop.AddPeriodic(0.1, [] {});  // wake up to look at the launcher
  bool launcher_died = false;
  loop.RunUntil([&] { return have_mesh || (launcher_died = !session.Running()); }, wall_limit_s);
  const int status = session.Stop();
  if (launcher_died || (status != 0 && !have_mesh)) {
    throw std::runtime_error("the session stopped before the episode ended (launcher exit " +
                             std::to_string(status) + "); see " + out + "/launcher.log and " + out +
                             "/run/*.log");
  }
  if (status != 0) {
    std::fprintf(stderr, "aurora-run: the session did not stop cleanly (launcher exit %d); see %s/run/*.log\n",
                 status, out.c_str());
  }
  *log = out + "/run/session.lcmlog";
  eval::EpisodeRecord r = eval::RecordFromLog(*log);
  r.finished = have_mesh && r.finished;
  r.wall_s = clock::MonotonicSeconds() - t0;
  r.truth = sim::LoadSimScene(config_dir + "/sim_scene.pbtxt").object;
  return r;
}

// The report of a recorded session.
int ReportFromLog(const std::string& log, const std::string& out) {
  using namespace aurora;
  const std::string config_dir = log.substr(0, log.find_last_of('/') + 1) + "config";
  eval::ReportInfo info;
  eval::EpisodeRecord r;
  try {
    eval::CheckLog(log);
    const auto camera = config::LoadConfig<config::CameraOptions>(config_dir + "/camera.pbtxt");
    const auto planner = config::LoadConfig<config::PlannerOptions>(config_dir + "/planner.pbtxt");
    if (!camera.has_sim()) {
      throw config::ConfigError(config_dir + "/camera.pbtxt: not a simulated camera: no ground truth to score against");
    }
    const std::string scene_path = config::ResolveConfigPath(config_dir + "/camera.pbtxt", camera.sim().sim_scene_file());
    const auto scene = config::LoadConfig<config::SimSceneOptions>(scene_path);
    r = eval::RecordFromLog(log);
    r.truth = sim::LoadSimScene(scene_path).object;
    info.object = scene.object();
    info.seed = scene.seed();
    info.planner = planner.strategy();
    info.budget_s = r.budget_s > 0 ? r.budget_s : planner.budget_s();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aurora-run: %s\n", e.what());
    return 2;
  }
  info.mode = "recorded session";
  info.log = log;
  if (!r.finished) {
    std::fprintf(stderr, "aurora-run: %s: the episode did not end in this recording (no mesh); scoring the last cloud\n",
                 log.c_str());
  }
  eval::EpisodeScores s;
  try {
    s = eval::Score(r);
    eval::WriteReport(out, info, r, s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aurora-run: %s: no report: %s (%zu plans recorded)\n",
                 log.c_str(), e.what(), r.plans.size());
    return 1;
  }
  std::printf("%s / %s (recorded): PCD F@2/5/10 %.3f/%.3f/%.3f, Mesh %.3f/%.3f/%.3f, closed %s, F-AUC %.3f -> %s/report.md\n",
              info.object.c_str(), info.planner.c_str(), s.pcd[0].f, s.pcd[1].f, s.pcd[2].f, s.mesh[0].f,
              s.mesh[1].f, s.mesh[2].f, r.mesh.watertight ? "yes" : "no", s.f_auc, out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  aurora::bus::KeepLargeBuffersInHeap();
  aurora::eval::EpisodeSpec spec;
  spec.config_dir = AURORA_CONFIG_DIR_FOR_TOOLS;
  std::string out, from_log;
  bool in_process = false;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--object") spec.object = value();
      else if (a == "--object-size-m") spec.object_size_m = std::stod(value());
      else if (a == "--planner") spec.planner = value();
      else if (a == "--seed") spec.seed = std::stoull(value());
      else if (a == "--budget-s") spec.budget_s = std::stod(value());
      else if (a == "--true-poses") {}  // the only pose source built so far
      else if (a == "--in-process") in_process = true;
      else if (a == "--rollouts") spec.rollouts = true;
      else if (a == "--out") out = value();
      else if (a == "--from-log") from_log = value();
      else throw std::invalid_argument("unknown argument '" + a + "'");
    }
  } catch (const std::exception& e) {
    return Usage(e.what());
  }
  if (out.empty()) return Usage("--out DIR is required");
  if (!(spec.budget_s > 0)) return Usage("--budget-s must be > 0");
  // Refuse what cannot work before anything runs: the planner, the out dir, the object.
  const auto names = aurora::planner::StrategyNames();
  if (std::find(names.begin(), names.end(), spec.planner) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    return Usage(("unknown planner '" + spec.planner + "' (built: " + known + ")").c_str());
  }
  mkdir(out.c_str(), 0755);
  if (access(out.c_str(), W_OK) != 0) {
    std::fprintf(stderr, "aurora-run: cannot write to the out dir '%s'\n", out.c_str());
    return 2;
  }
  if (!from_log.empty()) return ReportFromLog(from_log, out);
  if ((spec.rollouts || spec.planner == "oracle") && !in_process) {
    return Usage("rollouts (--rollouts, --planner oracle) need --in-process: they fork the one-process episode");
  }
  if (!in_process && aurora::tools::PathExists(out + "/run")) {
    std::fprintf(stderr, "aurora-run: '%s/run' holds an earlier recorded run; choose another --out or remove it\n",
                 out.c_str());
    return 2;
  }
  spec.work_dir = out;
  aurora::eval::EpisodeRecord r;
  std::string log;
  try {
    if (in_process) {
      r = aurora::eval::RunInProcess(spec);
    } else {
      aurora::eval::WriteEpisodeConfigs(spec, out + "/config", aurora::eval::EpisodeMode::kMultiProcess);
      r = RunMultiProcess(out, 600, &log);
    }
  } catch (const aurora::config::ConfigError& e) {
    std::fprintf(stderr, "aurora-run: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aurora-run: %s\n", e.what());
    return 1;
  }
  if (!r.finished) {
    std::fprintf(stderr, "aurora-run: the episode did not finish (no mesh) within the wall-clock limit\n");
    return 1;
  }
  aurora::eval::ReportInfo info;
  info.object = spec.object;
  info.planner = spec.planner;
  info.seed = spec.seed;
  info.budget_s = spec.budget_s;
  info.mode = in_process ? "in-process" : "multi-process";
  info.log = log;
  aurora::eval::EpisodeScores s;
  try {
    s = aurora::eval::Score(r);
    aurora::eval::WriteReport(out, info, r, s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aurora-run: %s\n", e.what());
    return 1;
  }
  std::printf("%s / %s (%s): PCD F@2/5/10 %.3f/%.3f/%.3f, Mesh %.3f/%.3f/%.3f, closed %s, F-AUC %.3f, "
              "%.1f s wall -> %s/report.md\n",
              spec.object.c_str(), spec.planner.c_str(), info.mode.c_str(), s.pcd[0].f, s.pcd[1].f, s.pcd[2].f,
              s.mesh[0].f, s.mesh[1].f, s.mesh[2].f, r.mesh.watertight ? "yes" : "no", s.f_auc, r.wall_s,
              out.c_str());
  return 0;
}
