#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "aurora/keyframe_t.hpp"
#include "aurora/mesh_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "aurora/plan_record_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "aurora/service_status_t.hpp"
#include "common/mesh/object_library.h"
#include "eval/tracking_metrics.h"
#include "services/fusion/core/fusion.h"

namespace aurora::bus {
class Bus;
}

namespace aurora::eval {

// What each action would actually have gained at one planning step (issue 5: Corr.).
struct StepRollout {
  int step = 0;
  double f5_before = 0, coverage_before = 0;  // the cloud at the planning instant
  std::array<double, 3> f5_gain{};            // per planner::kActions entry, after one segment
  std::array<double, 3> coverage_gain{};      // coverage = recall at 5 mm
  std::array<float, 3> scores{};              // the planner's scores
  int chosen = 0;                             // index into kActions
  double corr = 0;                            // Pearson(scores, f5_gain); NaN when undefined
  double regret = 0;                          // best f5 gain - the chosen action's
};

// What an episode produced, from its data-path messages alone (so a live run, a recorded log
// and a replay give the same record for the same messages).
struct EpisodeRecord {
  bool finished = false;  // the mesh came out (before the wall-clock limit)
  double wall_s = 0;
  double budget_s = 0;               // from the episode STOP
  mesh::ObjectModel truth;           // filled by the caller (the scene file)
  aurora::point_cloud_t cloud{};     // the final fused cloud
  aurora::mesh_t mesh{};             // the final mesh
  std::string fusion_no_mesh;        // fusion's reason when it could not mesh (its status), or ""
  std::string fusion_mesh_fallback;  // why fusion's mesh came from its fallback (its status), or ""
  std::vector<aurora::plan_record_t> plans;
  std::vector<double> plan_t_s;  // rig time of each plan's cloud since the start
  // The fused cloud as it stood at each whole second of rig time, 0 .. budget: the latest
  // cloud whose utime (the last keyframe it integrates) is not later than that instant.
  std::vector<std::vector<Eigen::Vector3f>> cloud_at_second;
  // Every keyframe once (by id), cut to its usable depth (fusion::CropToUsableDepth): the
  // evidence of the timeline's volume meshes.
  std::vector<fusion::DepthKeyframe> keyframe_data;
  int64_t frames_published = 0;  // AURORA_RGBD messages
  int64_t frames_tracked = 0;    // AURORA_OBJECT_POSE messages
  int64_t keyframes = 0;
  int64_t frames_missing = 0;  // frames the tracker never answered
  double tracker_ms_median = 0, fusion_ms_median = 0;
  int64_t start_utime = -1;           // the first hand state (rig time)
  std::vector<StepRollout> rollouts;  // in-process with rollouts only
  std::vector<TrackedPose> poses;     // every AURORA_OBJECT_POSE, in bus order
  int8_t pose_source = 0;             // object_pose_t POSE_SOURCE_* of the last pose; 0: none
};

// Builds an EpisodeRecord from messages in bus order.
class EpisodeRecorder {
 public:
  // Subscribes to the data-path channels on `bus` except the camera's (frames are counted by
  // the caller there: decoding every image again would cost more than the episode), and to
  // the fusion's status (its integration time).
  void Attach(bus::Bus* bus);
  // One message from a log; returns false when it does not decode (it is skipped).
  bool Feed(const std::string& channel, const void* data, int size);

  bool has_mesh() const { return has_mesh_; }
  // The record so far, with the timeline computed.
  EpisodeRecord Finish() const;

  void OnHandState(int64_t utime);
  void OnFrame() { ++record_.frames_published; }
  void OnFrames(int64_t count) { record_.frames_published += count; }
  void OnPose(const aurora::object_pose_t& pose);
  void OnCloud(const aurora::point_cloud_t& cloud);
  void OnPlan(const aurora::plan_record_t& plan);
  void OnMesh(const aurora::mesh_t& mesh);
  void OnKeyframe(const aurora::keyframe_t& keyframe);
  void OnEpisodeStop(double budget_s);
  void OnFusionMs(double ms) { fusion_ms_.push_back(ms); }
  void OnStatus(const aurora::service_status_t& status);

 private:
  EpisodeRecord record_;
  bool has_mesh_ = false;
  bool stop_seen_ = false;  // fusion's reasons about the mesh count from the episode's STOP on
  std::vector<std::pair<int64_t, std::vector<Eigen::Vector3f>>> clouds_;  // (utime, points)
  int64_t newest_cloud_seq_ = -1;
  std::vector<double> tracker_ms_, fusion_ms_;
  int64_t last_hand_utime_ = -1;
  std::map<int32_t, fusion::DepthKeyframe> keyframes_;  // by id
};

// Thrown for a log that is missing, unreadable or corrupt.
class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads a whole lcm-logger log: every event in order. @throws LogError naming the file and,
// for a corrupt log, the event and byte offset where reading stopped.
struct LogEvent {
  int64_t timestamp_us;
  std::string channel;
  std::vector<uint8_t> data;
};
std::vector<LogEvent> ReadLog(const std::string& path);

// Checks the log can be read to its end without loading it. @throws LogError.
void CheckLog(const std::string& path);

// The episode recorded in a log. @throws LogError.
EpisodeRecord RecordFromLog(const std::string& path);

}  // namespace aurora::eval
