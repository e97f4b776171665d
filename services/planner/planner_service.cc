#include "services/planner/planner_service.h"

#include <stdexcept>

#include "aurora/hand_command_t.hpp"
#include "aurora/plan_record_t.hpp"
#include "common/bus/channels.h"
#include "common/bus/clock.h"
#include "common/config/config_loader.h"
#include "common/geometry/pose.h"

namespace aurora::planner {

PlannerService::PlannerService(const config::PlannerOptions& options,
                               const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      commands_(context.status->Counter("commands")),
      episodes_(context.status->Counter("episodes")),
      waits_for_fusion_(context.status->Counter("waits_for_fusion")) {
  try {
    strategy_ = MakeStrategy(options.strategy(), options);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(context.config_path + ": field 'strategy': " + e.what());
  }
  if (options.strategy() == "oracle" && !options.oracle_allowed()) {
    throw config::ConfigError(context.config_path +
                              ": field 'strategy': the oracle needs the in-process runner's rollouts "
                              "(aurora-run --in-process --planner oracle); it cannot run in a session");
  }
  if (options.has_rig_calibration_file()) {
    input_.X_WC = config::LoadRig(config::ResolveConfigPath(context.config_path,
                                                            options.rig_calibration_file()))
                      .X_WC;
  }
  input_.seed = options.seed();
  input_.segment_rotation_rad =
      options.rotation_rate_deg_s() * options.segment_duration_s() * 3.14159265358979323846 / 180.0;
  context_.bus->Subscribe<aurora::hand_state_t>(
      channels::kHandState, [this](const aurora::hand_state_t& s) { OnHandState(s); });
  context_.bus->Subscribe<aurora::object_pose_t>(
      channels::kObjectPose, [this](const aurora::object_pose_t& p) { OnObjectPose(p); });
  context_.bus->Subscribe<aurora::point_cloud_t>(
      channels::kFusedCloud, [this](const aurora::point_cloud_t& c) { OnCloud(c); });
  context_.bus->Subscribe<aurora::episode_control_t>(
      channels::kEpisode, [this](const aurora::episode_control_t& c) { OnEpisode(c); });
}

void PlannerService::OnHandState(const aurora::hand_state_t& state) {
  hand_utime_ = state.utime;
  if (!active_ && !done_ && options_.autostart()) StartEpisode(state.utime, options_.budget_s());
  if (!active_) return;
  if (pending_seq_ >= 0 && state.command_seq == pending_seq_ && state.segment_done) {
    pending_seq_ = -1;
    awaiting_plan_ = true;
    segment_end_utime_ = state.utime;
    MaybePlan();
  }
}

void PlannerService::OnObjectPose(const aurora::object_pose_t& pose) {
  input_.X_WO = input_.X_WC * geometry::FromLcm(pose.X_CO);
  if (pose.is_keyframe) last_keyframe_utime_ = std::max(last_keyframe_utime_, pose.utime);
}

void PlannerService::OnCloud(const aurora::point_cloud_t& cloud) {
  cloud_utime_ = std::max(cloud_utime_, cloud.utime);
  cloud_points_ = cloud.num_points;
  input_.points_O.resize(cloud.p_m.size());
  for (size_t i = 0; i < cloud.p_m.size(); ++i) {
    input_.points_O[i] = Eigen::Vector3f(cloud.p_m[i][0], cloud.p_m[i][1], cloud.p_m[i][2]);
  }
  input_.view_dirs_O.resize(cloud.view_dir.size());
  for (size_t i = 0; i < cloud.view_dir.size(); ++i) {
    input_.view_dirs_O[i] =
        Eigen::Vector3f(cloud.view_dir[i][0], cloud.view_dir[i][1], cloud.view_dir[i][2]);
  }
  MaybePlan();
}

void PlannerService::OnEpisode(const aurora::episode_control_t& control) {
  if (control.command == aurora::episode_control_t::COMMAND_START) {
    StartEpisode(hand_utime_, control.budget_s > 0 ? control.budget_s : options_.budget_s());
  } else if (control.command == aurora::episode_control_t::COMMAND_STOP ||
             control.command == aurora::episode_control_t::COMMAND_ABORT) {
    if (active_) EndEpisode(hand_utime_);
  }
}

void PlannerService::StartEpisode(int64_t utime, double budget_s) {
  active_ = true;
  budget_s_ = budget_s;
  start_utime_ = utime;
  step_ = 0;
  pending_seq_ = -1;
  awaiting_plan_ = true;  // the first action: at once
  segment_end_utime_ = utime;
  ++episodes_;
  MaybePlan();
}

void PlannerService::MaybePlan() {
  if (!active_ || !awaiting_plan_) return;
  // Fusion has caught up when it has integrated the last keyframe the tracker announced.
  if (last_keyframe_utime_ > cloud_utime_) {
    ++waits_for_fusion_;
    return;
  }
  awaiting_plan_ = false;
  if ((segment_end_utime_ - start_utime_) * 1e-6 + 1e-6 >= budget_s_) {
    EndEpisode(segment_end_utime_);
    return;
  }
  const double t0 = bus::MonotonicSeconds();
  input_.step = step_;
  const Decision d = strategy_->Plan(input_);
  const auto planning_ms = static_cast<float>(1e3 * (bus::MonotonicSeconds() - t0));
  if (on_decision_) {
    // The hook may hold the decision back (the runner forks outside LCM's handler).
    const std::optional<Decision> hooked = on_decision_(input_, d);
    if (!hooked) {
      held_planning_ms_ = planning_ms;
      held_ = true;
      return;
    }
    Commit(*hooked, planning_ms);
    return;
  }
  Commit(d, planning_ms);
}

void PlannerService::Resolve(const Decision& d) {
  if (!held_) return;
  held_ = false;
  Commit(d, held_planning_ms_);
}

void PlannerService::Commit(const Decision& d, float planning_ms) {
  const auto axis = static_cast<int8_t>(d.action);

  aurora::plan_record_t rec{};
  rec.utime = cloud_utime_ >= 0 ? cloud_utime_ : segment_end_utime_;
  rec.step = step_;
  rec.planner = strategy_->name();
  rec.chosen_action = axis;
  rec.num_actions = static_cast<int8_t>(kActions.size());
  for (size_t i = 0; i < kActions.size(); ++i) {
    rec.action.push_back(static_cast<int8_t>(kActions[i]));
    rec.score.push_back(d.scores[i]);
  }
  for (int k = 0; k < 3; ++k) {
    rec.nbv_dir_O[k] = d.nbv_dir_O[k];
    rec.nbv_dir_W[k] = d.nbv_dir_W[k];
  }
  rec.num_directions = d.num_directions;
  rec.num_hits = d.num_hits;
  rec.num_misses = d.num_misses;
  rec.num_interpolated = d.num_interpolated;
  rec.u_q95 = d.u_q95;
  rec.u_mean = d.u_mean;
  rec.u_max = d.u_max;
  rec.u_eta_max = d.u_eta_max;
  rec.gp_update_ms = d.gp_update_ms;
  rec.scoring_ms = d.scoring_ms;
  rec.action_mapping_ms = d.action_mapping_ms;
  rec.cloud_points = cloud_points_;
  rec.total_ms = planning_ms;
  context_.bus->Publish(channels::kPlan, rec);
  Command(axis, segment_end_utime_);
  ++step_;
}

void PlannerService::Command(int8_t axis, int64_t utime) {
  aurora::hand_command_t c{};
  c.utime = utime;  // the hand's clock: in lockstep, sim time
  c.seq = ++command_seq_;
  c.source = "planner";
  c.axis = axis;
  c.segment_duration_s = axis == aurora::hand_command_t::AXIS_STOP ? 0 : options_.segment_duration_s();
  context_.bus->Publish(channels::kHandCommand, c);
  ++commands_;
  if (axis != aurora::hand_command_t::AXIS_STOP) pending_seq_ = c.seq;
}

void PlannerService::EndEpisode(int64_t utime) {
  if (on_end_) on_end_(input_);
  Command(aurora::hand_command_t::AXIS_STOP, utime);
  aurora::episode_control_t stop{};
  stop.utime = utime;
  stop.command = aurora::episode_control_t::COMMAND_STOP;
  stop.planner = strategy_->name();
  stop.budget_s = budget_s_;
  context_.bus->Publish(channels::kEpisode, stop);
  active_ = false;
  done_ = true;
  pending_seq_ = -1;
  awaiting_plan_ = false;
}

}  // namespace aurora::planner
