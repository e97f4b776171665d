#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "aurora/episode_control_t.hpp"
#include "aurora/hand_state_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "common/bus/service_context.h"
#include "common/config/rig_calibration.h"
#include "services/planner/proto/planner_options.pb.h"
#include "services/planner/strategy.h"

namespace aurora::planner {

// The planner service and the episode logic (DESIGN.md §3):
// - an episode starts at an episode START on AURORA_EPISODE, or at the first hand state when
//   `autostart` is set; its first action is commanded at once;
// - it replans when the hand reports the end of the segment it commanded *and* fusion has
//   integrated every keyframe up to then (a cloud on AURORA_FUSED_CLOUD whose utime is that of
//   the last keyframe announced on AURORA_OBJECT_POSE), so decisions depend on data, not on
//   the machine's speed;
// - at the budget (hand time since the start) it stops the hand and publishes an episode STOP
//   (fusion extracts the mesh);
// - every step publishes a plan record on AURORA_PLAN with every action's score.
// Commands carry source "planner"; the planner's heartbeat keeps the hand's watchdog quiet.
class PlannerService {
 public:
  // @throws config::ConfigError for an unknown strategy.
  PlannerService(const config::PlannerOptions& options, const bus::ServiceContext& context);

  int step() const { return step_; }

  // For the in-process runner's counterfactual rollouts (and the oracle): called with every
  // decision before it is commanded; it may replace it, or hold it back (nullopt) until
  // Resolve() gives the decision to command; and at the episode's end with the input as it
  // stands then.
  using DecisionHook = std::function<std::optional<Decision>(const PlanningInput&, const Decision&)>;
  using EndHook = std::function<void(const PlanningInput&)>;
  void SetHooks(DecisionHook on_decision, EndHook on_end) {
    on_decision_ = std::move(on_decision);
    on_end_ = std::move(on_end);
  }
  // Commands a decision the hook held back (no-op when none is held).
  void Resolve(const Decision& d);
  bool episode_active() const { return active_; }

 private:
  void OnHandState(const aurora::hand_state_t& state);
  void OnObjectPose(const aurora::object_pose_t& pose);
  void OnCloud(const aurora::point_cloud_t& cloud);
  void OnEpisode(const aurora::episode_control_t& control);

  void StartEpisode(int64_t utime, double budget_s);
  void MaybePlan();
  void Commit(const Decision& d, float planning_ms);  // plan record, command, next step
  void Command(int8_t axis, int64_t utime);
  void EndEpisode(int64_t utime);

  const config::PlannerOptions options_;
  bus::ServiceContext context_;
  std::unique_ptr<Strategy> strategy_;

  bool active_ = false;
  bool done_ = false;               // an autostarted episode runs once
  double budget_s_ = 0;
  int64_t start_utime_ = 0;
  int64_t hand_utime_ = 0;          // latest hand state
  int step_ = 0;
  int64_t command_seq_ = 0;
  int64_t pending_seq_ = -1;        // the segment being executed
  bool awaiting_plan_ = false;      // its end was reported; plan once fusion has caught up
  int64_t segment_end_utime_ = 0;
  int64_t last_keyframe_utime_ = -1;
  int64_t cloud_utime_ = -1;
  int32_t cloud_points_ = 0;
  PlanningInput input_;             // the latest cloud, pose and the rig, for the strategy
  DecisionHook on_decision_;
  EndHook on_end_;
  bool held_ = false;
  float held_planning_ms_ = 0;

  int64_t& commands_;
  int64_t& episodes_;
  int64_t& waits_for_fusion_;
};

}  // namespace aurora::planner
