#pragma once

#include <string>

#include "eval/episode_config.h"
#include "eval/episode_record.h"
#include "eval/report.h"

namespace aurora::eval {

// One episode as aurora-run asks for it.
inline constexpr double kInProcessWallLimitS = 300;
inline constexpr double kMultiProcessWallLimitS = 600;

struct RunRequest {
  EpisodeSpec spec;         // spec.work_dir: set to out_dir by RunEpisode
  std::string out_dir;      // the report, the configs and (multi-process) the recording
  bool in_process = false;  // one memq:// process; else procman/sim.pmd, one process each
  // The episode's wall-clock limit (a safety net against a stall; a loaded or niced machine
  // needs more): 0 is the mode's default, kInProcessWallLimitS or kMultiProcessWallLimitS.
  double wall_limit_s = 0;
};

// The wall-clock limit `request` runs under (its own, or its mode's default).
double WallLimitS(const RunRequest& request);

// Why `request` cannot run, "" when it can: no out dir, a budget not > 0, an unknown planner
// (the message lists the built ones), rollouts without in-process. Looks at nothing on disk.
std::string CheckRunRequest(const RunRequest& request);

// Creates `out_dir` and says why it cannot be used, "" when it can: not writable, or (with
// `needs_fresh_run_dir`) a `run` folder in it from an earlier recording.
std::string PrepareOutDir(const std::string& out_dir, bool needs_fresh_run_dir);

// Runs the episode: in process, or every service a process launched from procman/sim.pmd on
// a multicast URL of its own and recorded into out_dir/run/session.lcmlog (then `*log` names
// it and the record is read back from it). The configs go to out_dir/config.
// @throws config::ConfigError for a bad object or config; std::runtime_error when the
// session cannot start or stops before the episode ends.
EpisodeRecord RunEpisode(const RunRequest& request, std::string* log);

// The report's header for an episode run from `request`.
ReportInfo InfoFor(const RunRequest& request, const std::string& log);

// A recorded session (e.g. ./aurora demo's) with its object and planner from the configs
// recorded beside the log (LOG's folder/config).
struct RecordedSession {
  EpisodeRecord record;
  ReportInfo info;
};
// @throws LogError for a missing or corrupt log; config::ConfigError for missing or bad
// configs, or a camera that is not simulated (no ground truth).
RecordedSession LoadRecordedSession(const std::string& log);

// Scores the episode and writes its report into `out_dir` (WriteReport).
// @throws std::runtime_error when it cannot be scored or written.
EpisodeScores ScoreAndWriteReport(const std::string& out_dir, const ReportInfo& info,
                                  const EpisodeRecord& record);

// One line for the terminal: the object, the planner, the F-scores and where the report is.
std::string SummaryLine(const ReportInfo& info, const EpisodeRecord& record,
                        const EpisodeScores& scores, const std::string& out_dir);

}  // namespace aurora::eval
