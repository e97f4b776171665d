#include "eval/run_episode.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <stdexcept>

#include "common/bus/bus.h"
#include "common/bus/channels.h"
#include "common/bus/event_loop.h"
#include "common/clock/clock.h"
#include "common/config/config_loader.h"
#include "common/proto/sim_scene.pb.h"
#include "common/sim/sim_scene.h"
#include "eval/episode_runner.h"
#include "eval/session_launcher.h"
#include "services/camera/proto/camera_options.pb.h"
#include "services/planner/core/strategy.h"
#include "services/planner/proto/planner_options.pb.h"
#include "services/tracker/proto/tracker_options.pb.h"

namespace aurora::eval {
namespace {

// The multi-process episode: the record read back from the session's log.
EpisodeRecord RunMultiProcess(const std::string& out, double wall_limit_s, std::string* log) {
  const std::string config_dir = out + "/config";
  const std::string url = PrivateLcmUrl();
  const double t0 = clock::MonotonicSeconds();
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    throw std::runtime_error("cannot open LCM at " + url +
                             " (is multicast set up? ./aurora setup)");
  }
  bus::EventLoop loop(&lcm);
  bus::Bus probe(&lcm, bus::BusOptions{"aurora-run", 5, 1000});
  bool have_mesh = false;
  probe.Subscribe<aurora::mesh_t>(channels::kMesh,
                                  [&](const aurora::mesh_t&) { have_mesh = true; });
  probe.Subscribe<aurora::plan_record_t>(channels::kPlan, [&](const aurora::plan_record_t& p) {
    std::printf("  plan step %d: %s (%.1f ms)\n", p.step, ActionName(p.chosen_action), p.total_ms);
    std::fflush(stdout);
  });
  SessionLauncher session("start-sim", out, config_dir, url);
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
    std::fprintf(
        stderr,
        "aurora-run: the session did not stop cleanly (launcher exit %d); see %s/run/*.log\n",
        status, out.c_str());
  }
  *log = out + "/run/session.lcmlog";
  EpisodeRecord r = RecordFromLog(*log);
  r.finished = have_mesh && r.finished;
  r.wall_s = clock::MonotonicSeconds() - t0;
  r.truth = sim::LoadSimScene(config_dir + "/sim_scene.pbtxt").object;
  return r;
}

}  // namespace

std::string CheckRunRequest(const RunRequest& request) {
  if (request.out_dir.empty()) return "--out DIR is required";
  if (!(request.spec.budget_s > 0)) return "--budget-s must be > 0";
  const auto names = planner::StrategyNames();
  if (std::find(names.begin(), names.end(), request.spec.planner) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    return "unknown planner '" + request.spec.planner + "' (built: " + known + ")";
  }
  if ((request.spec.rollouts || request.spec.planner == "oracle") && !request.in_process) {
    return "rollouts (--rollouts, --planner oracle) need --in-process: they fork the one-process "
           "episode";
  }
  return "";
}

std::string PrepareOutDir(const std::string& out_dir, bool needs_fresh_run_dir) {
  mkdir(out_dir.c_str(), 0755);
  if (access(out_dir.c_str(), W_OK) != 0) return "cannot write to the out dir '" + out_dir + "'";
  if (needs_fresh_run_dir && PathExists(out_dir + "/run")) {
    return "'" + out_dir + "/run' holds an earlier recording; choose another --out or remove it";
  }
  return "";
}

double WallLimitS(const RunRequest& request) {
  if (request.wall_limit_s > 0) return request.wall_limit_s;
  return request.in_process ? kInProcessWallLimitS : kMultiProcessWallLimitS;
}

EpisodeRecord RunEpisode(const RunRequest& request, std::string* log) {
  EpisodeSpec spec = request.spec;
  spec.work_dir = request.out_dir;
  log->clear();
  if (request.in_process) return RunInProcess(spec, WallLimitS(request));
  WriteEpisodeConfigs(spec, request.out_dir + "/config", EpisodeMode::kMultiProcess);
  return RunMultiProcess(request.out_dir, WallLimitS(request), log);
}

namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The pose and mask sources of the tracker config in `config_dir`.
void SetSources(const std::string& config_dir, ReportInfo* info) {
  const auto tracker = config::LoadConfig<config::TrackerOptions>(config_dir + "/tracker.pbtxt");
  info->pose_source = Lower(config::TrackerOptions::PoseSource_Name(tracker.pose_source()));
  info->mask_source = Lower(config::TrackerOptions::MaskSource_Name(tracker.mask_source()));
}

}  // namespace

ReportInfo InfoFor(const RunRequest& request, const std::string& log) {
  ReportInfo info;
  SetSources(request.out_dir + "/config", &info);
  info.object = request.spec.object;
  info.planner = request.spec.planner;
  info.seed = request.spec.seed;
  info.budget_s = request.spec.budget_s;
  info.mode = request.in_process ? "in-process" : "multi-process";
  info.log = log;
  return info;
}

RecordedSession LoadRecordedSession(const std::string& log) {
  const std::string config_dir = log.substr(0, log.find_last_of('/') + 1) + "config";
  CheckLog(log);
  const auto camera = config::LoadConfig<config::CameraOptions>(config_dir + "/camera.pbtxt");
  const auto planner = config::LoadConfig<config::PlannerOptions>(config_dir + "/planner.pbtxt");
  if (!camera.has_sim()) {
    throw config::ConfigError(
        config_dir + "/camera.pbtxt: not a simulated camera: no ground truth to score against");
  }
  const std::string scene_path =
      config::ResolveConfigPath(config_dir + "/camera.pbtxt", camera.sim().sim_scene_file());
  const auto scene = config::LoadConfig<config::SimSceneOptions>(scene_path);
  RecordedSession s;
  s.record = RecordFromLog(log);
  s.record.truth = sim::LoadSimScene(scene_path).object;
  s.info.object = scene.object();
  s.info.seed = scene.seed();
  s.info.planner = planner.strategy();
  s.info.budget_s = s.record.budget_s > 0 ? s.record.budget_s : planner.budget_s();
  s.info.mode = "recorded session";
  SetSources(config_dir, &s.info);
  s.info.log = log;
  return s;
}

EpisodeScores ScoreAndWriteReport(const std::string& out_dir, const ReportInfo& info,
                                  const EpisodeRecord& record) {
  const EpisodeScores s = Score(record, info.compare_poisson);
  WriteReport(out_dir, info, record, s);
  return s;
}

std::string SummaryLine(const ReportInfo& info, const EpisodeRecord& r, const EpisodeScores& s,
                        const std::string& out_dir) {
  const bool recorded = info.mode == "recorded session";
  char wall[48] = "";
  if (!recorded) std::snprintf(wall, sizeof(wall), ", %.1f s wall", r.wall_s);
  char line[1024];
  std::snprintf(line, sizeof(line),
                "%s / %s (%s): PCD F@2/5/10 %.3f/%.3f/%.3f, Mesh %.3f/%.3f/%.3f, closed %s, "
                "F-AUC %.3f%s -> %s/report.md",
                info.object.c_str(), info.planner.c_str(),
                recorded ? "recorded" : info.mode.c_str(), s.pcd[0].f, s.pcd[1].f, s.pcd[2].f,
                s.mesh[0].f, s.mesh[1].f, s.mesh[2].f, r.mesh.watertight ? "yes" : "no", s.f_auc,
                wall, out_dir.c_str());
  return line;
}

}  // namespace aurora::eval
