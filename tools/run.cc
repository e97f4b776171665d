// aurora-run: one closed-loop episode (camera -> tracker -> fusion -> planner -> hand), written
// up.
//
//   aurora-run --object NAME|PATH [--object-size-m S] [--planner P] [--seed N] [--budget-s 30]
//              [--true-poses] [--in-process [--rollouts]] --out DIR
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
//
// Exit codes: 0 written up, 1 the episode or its report failed, 2 refused input.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/bus/allocator_tuning.h"
#include "common/config/config_loader.h"
#include "eval/run_episode.h"
#include "tools/flags.h"

namespace {

int Fail(const std::string& why, int code) {
  std::fprintf(stderr, "aurora-run: %s\n", why.c_str());
  return code;
}

// The report of a recorded session.
int ReportFromLog(const std::string& log, const std::string& out) {
  using namespace aurora;
  eval::RecordedSession session;
  try {
    session = eval::LoadRecordedSession(log);
  } catch (const std::exception& e) {
    return Fail(e.what(), 2);
  }
  if (!session.record.finished) {
    std::fprintf(stderr,
                 "aurora-run: %s: the episode did not end in this recording (no mesh); scoring the "
                 "last cloud\n",
                 log.c_str());
  }
  try {
    const eval::EpisodeScores s = eval::ScoreAndWriteReport(out, session.info, session.record);
    std::printf("%s\n", eval::SummaryLine(session.info, session.record, s, out).c_str());
  } catch (const std::exception& e) {
    return Fail(log + ": no report: " + e.what() + " (" +
                    std::to_string(session.record.plans.size()) + " plans recorded)",
                1);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace aurora;
  bus::KeepLargeBuffersInHeap();
  eval::RunRequest request;
  // The shipped configs, or those of AURORA_CONFIG_DIR (as ./aurora documents) or --config-dir.
  request.spec.config_dir = AURORA_CONFIG_DIR_FOR_TOOLS;
  if (const char* env = std::getenv("AURORA_CONFIG_DIR"); env != nullptr && *env != '\0') {
    request.spec.config_dir = env;
  }
  std::string from_log;
  CLI::App app{
      "One closed-loop episode, written up into DIR (report.json, report.md, figures, "
      "fused.ply, mesh.ply).",
      "aurora-run"};
  app.add_option("--object", request.spec.object, "a built-in object or a mesh file")
      ->capture_default_str();
  app.add_option("--object-size-m", request.spec.object_size_m,
                 "largest side of the object (0: its own size)")
      ->check(tools::NonNegative());
  app.add_option("--planner", request.spec.planner, "the planner strategy")->capture_default_str();
  app.add_option("--seed", request.spec.seed, "the scene's seed")
      ->check(tools::NonNegative())
      ->capture_default_str();
  app.add_option("--budget-s", request.spec.budget_s, "the episode's budget of rig time")
      ->check(tools::Positive())
      ->capture_default_str();
  app.add_flag("--true-poses", request.spec.true_poses,
               "the simulator's object pose and mask (config/tracker_truth.pbtxt) instead of "
               "config/tracker.pbtxt's sources");
  app.add_flag("--in-process", request.in_process,
               "every service on one memq:// bus in this process (batch speed)");
  app.add_flag("--rollouts", request.spec.rollouts,
               "with --in-process: measure every action's actual gain at every step (Corr.)");
  bool compare_poisson = false;
  app.add_flag("--compare-poisson", compare_poisson,
               "also mesh the final cloud with screened Poisson (report.json mesh_checks)");
  app.add_option("--planner-options", request.spec.planner_options_text,
                 "PlannerOptions text merged over the shipped planner.pbtxt, e.g. "
                 "'ray_gpis { nbv_mapping: REACH }'");
  app.add_option("--out", request.out_dir, "the report's folder")->required();
  app.add_option("--wall-limit-s", request.wall_limit_s,
                 "give up on an episode (and a rollout's child) this long after its start "
                 "(default 300 in process, 600 otherwise)")
      ->check(CLI::PositiveNumber);
  app.add_option("--config-dir", request.spec.config_dir,
                 "the configs each episode's own are made from (default: AURORA_CONFIG_DIR, else "
                 "the shipped config/)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--from-log", from_log, "write the report of this recorded session instead");
  if (const auto code = tools::ParseFlags(app, argc, argv)) return *code;

  // Refuse what cannot work before anything runs: the planner, the out dir, the object.
  if (const std::string why = eval::CheckRunRequest(request); !why.empty() && from_log.empty()) {
    return tools::UsageError(app, why);
  }
  const bool records_here = from_log.empty() && !request.in_process;
  if (const std::string why = eval::PrepareOutDir(request.out_dir, records_here); !why.empty()) {
    return Fail(why, 2);
  }
  if (!from_log.empty()) return ReportFromLog(from_log, request.out_dir);
  eval::EpisodeRecord r;
  std::string log;
  try {
    r = eval::RunEpisode(request, &log);
  } catch (const config::ConfigError& e) {
    return Fail(e.what(), 2);
  } catch (const std::exception& e) {
    return Fail(e.what(), 1);
  }
  if (!r.finished) {
    char why[200];
    std::snprintf(why, sizeof(why),
                  "the episode did not finish (no mesh) within the wall-clock limit of %g s "
                  "(--wall-limit-s; a loaded or niced machine needs more)",
                  eval::WallLimitS(request));
    return Fail(why, 1);
  }
  eval::ReportInfo info = eval::InfoFor(request, log);
  info.compare_poisson = compare_poisson;
  try {
    const eval::EpisodeScores s = eval::ScoreAndWriteReport(request.out_dir, info, r);
    std::printf("%s\n", eval::SummaryLine(info, r, s, request.out_dir).c_str());
  } catch (const std::exception& e) {
    return Fail(e.what(), 1);
  }
  return 0;
}
