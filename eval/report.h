#pragma once

#include <string>
#include <vector>

#include "eval/episode_record.h"
#include "eval/metrics.h"

namespace aurora::eval {

// Who ran the episode, for the report's header.
struct ReportInfo {
  std::string object, planner, pose_source = "true", mode;  // mode: in-process | multi-process
  uint64_t seed = 0;
  double budget_s = 0;
  std::string log;  // the recorded log, if any
};

// The figures of an episode (DESIGN.md §7).
struct EpisodeScores {
  std::vector<FScore> pcd, mesh;          // at 2, 5, 10 mm
  std::vector<double> f5_at_second;       // PCD F@5 of the cloud at each whole second
  std::vector<double> q95_at_second;      // q95 of U from the latest plan record; NaN if none
  double f_auc = 0;
};

EpisodeScores Score(const EpisodeRecord& r);

// Writes DIR/report.json, DIR/report.md, DIR/fused.ply and DIR/mesh.ply.
// @throws std::runtime_error naming a file that cannot be written.
void WriteReport(const std::string& dir, const ReportInfo& info, const EpisodeRecord& r,
                 const EpisodeScores& s);

// "-x", "-y", "+z" or "stop" for a hand_command_t AXIS_* value.
const char* ActionName(int8_t axis);

}  // namespace aurora::eval
