#include "services/planner/planner_service.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "aurora/cloud_request_t.hpp"
#include "aurora/hand_command_t.hpp"
#include "aurora/plan_record_t.hpp"
#include "common/bus/allocator_tuning.h"
#include "common/bus/channels.h"
#include "common/clock/clock.h"
#include "common/config/config_loader.h"
#include "common/config/state_file.h"
#include "common/geometry/angles.h"
#include "common/wire/axis_wire.h"
#include "common/wire/cloud_wire.h"
#include "common/wire/pose_wire.h"

namespace aurora::planner {

namespace {

Episode::Options EpisodeOptions(const config::PlannerOptions& options) {
  Episode::Options o;
  o.wait_timeout_s = options.wait_timeout_s();
  o.min_remaining_s = 0.5 * options.segment_duration_s();
  return o;
}

const char* FallbackName(PlanFallback f) {
  switch (f) {
    case PlanFallback::kNone:
      return "none";
    case PlanFallback::kPoseTimeout:
      return "no tracker pose at/after the segment end";
    case PlanFallback::kFusionTimeout:
      return "fusion had not integrated the keyframes up to the segment end";
  }
  return "?";
}

static_assert(static_cast<int8_t>(PlanFallback::kNone) == aurora::plan_record_t::FALLBACK_NONE);
static_assert(static_cast<int8_t>(PlanFallback::kPoseTimeout) ==
              aurora::plan_record_t::FALLBACK_POSE_TIMEOUT);
static_assert(static_cast<int8_t>(PlanFallback::kFusionTimeout) ==
              aurora::plan_record_t::FALLBACK_FUSION_TIMEOUT);

}  // namespace

PlannerService::PlannerService(const config::PlannerOptions& options,
                               const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      episode_(EpisodeOptions(options)),
      restored_(context.status->Counter("restored_from_checkpoint")),
      commands_(context.status->Counter("commands")),
      episodes_(context.status->Counter("episodes")),
      waits_for_fusion_(context.status->Counter("waits_for_fusion")),
      fallback_plans_(context.status->Counter("fallback_plans")),
      commands_resent_(context.status->Counter("commands_resent")),
      cloud_requests_(context.status->Counter("cloud_requests")),
      stops_resent_(context.status->Counter("stops_resent")) {
  if (const std::string dir = config::RunDir(); !dir.empty()) {
    checkpoint_path_ = dir + "/planner_state.pbtxt";
    config::PlannerCheckpoint c;
    std::string error;
    if (config::LoadStateText(checkpoint_path_, &c, &error)) {
      checkpoint_ = c;
    } else if (!error.empty()) {
      context_.status->ReportError(error + "; starting afresh");
    }
  }
  try {
    strategy_ = MakeStrategy(options.strategy(), options);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(context.config_path + ": field 'strategy': " + e.what());
  }
  if (options.strategy() == "oracle" && !options.oracle_allowed()) {
    throw config::ConfigError(
        context.config_path +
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
      options.rotation_rate_deg_s() * options.segment_duration_s() * geometry::kPi / 180.0;
  context_.bus->Subscribe<aurora::hand_state_t>(
      channels::kHandState, [this](const aurora::hand_state_t& s) { OnHandState(s); });
  context_.bus->Subscribe<aurora::object_pose_t>(
      channels::kObjectPose, [this](const aurora::object_pose_t& p) { OnObjectPose(p); });
  context_.bus->Subscribe<aurora::point_cloud_t>(
      channels::kFusedCloud, [this](const aurora::point_cloud_t& c) { OnCloud(c); });
  context_.bus->Subscribe<aurora::episode_control_t>(
      channels::kEpisode, [this](const aurora::episode_control_t& c) { OnEpisode(c); });
  // The bounded waits: a plan that waits for data is looked at again at least this often.
  context_.bus->Subscribe<aurora::mesh_t>(channels::kMesh, [this](const aurora::mesh_t&) {
    if (!stop_unacked_) return;
    stop_unacked_ = false;
    MaybeStartNextEpisode();
  });
  wait_timer_ = context_.loop->AddPeriodic(0.1, [this] {
    RepeatStart();
    ResendUnacknowledged();
    RepeatUnansweredStop();
    MaybePlan();
  });
}

PlannerService::~PlannerService() { context_.loop->Cancel(wait_timer_); }

void PlannerService::MaybeRestore(const aurora::hand_state_t& state) {
  const config::PlannerCheckpoint c = *checkpoint_;
  checkpoint_.reset();
  const bool ours = c.command_seq() > 0 && state.command_seq == c.command_seq();
  if (!ours) {
    std::fprintf(stderr,
                 "planner: checkpoint %s is not this hand's (hand at command %lld, checkpoint "
                 "at %lld): a new episode\n",
                 checkpoint_path_.c_str(), static_cast<long long>(state.command_seq),
                 static_cast<long long>(c.command_seq()));
    return;
  }
  session_ = c.session();
  command_seq_ = c.command_seq();
  done_ = c.done();
  Episode::Saved e;
  e.active = c.active();
  e.awaiting = c.awaiting();
  e.budget_s = c.budget_s();
  e.start_utime = c.start_utime();
  e.segment_end_utime = c.segment_end_utime();
  e.pending_seq = c.pending_seq();
  e.step = c.step();
  e.commanded = c.commanded();
  episode_.Restore(e, clock::MonotonicSeconds());
  episodes_ = c.episodes_started();
  episode_id_ = c.episode_id();
  ++restored_;
  std::fprintf(stderr,
               "planner: carrying on from %s: step %d, command %lld, %.1f s of %.1f s budget "
               "used%s\n",
               checkpoint_path_.c_str(), e.step, static_cast<long long>(command_seq_),
               (e.segment_end_utime - e.start_utime) * 1e-6, e.budget_s,
               done_ ? ", episode ended" : "");
}

void PlannerService::SaveCheckpoint() {
  if (checkpoint_path_.empty()) return;
  const Episode::Saved e = episode_.Save();
  config::PlannerCheckpoint c;
  c.set_session(session_);
  c.set_command_seq(command_seq_);
  c.set_done(done_);
  c.set_active(e.active);
  c.set_awaiting(e.awaiting);
  c.set_budget_s(e.budget_s);
  c.set_start_utime(e.start_utime);
  c.set_segment_end_utime(e.segment_end_utime);
  c.set_pending_seq(e.pending_seq);
  c.set_step(e.step);
  c.set_commanded(e.commanded);
  c.set_written_utime(clock::WallClockUtime());
  c.set_strategy(strategy_->name());
  c.set_episodes_started(static_cast<int32_t>(episodes_));
  c.set_episode_id(episode_id_);
  std::string error;
  if (!config::SaveStateText(checkpoint_path_, c, &error)) {
    context_.status->ReportError(error + " (the planner checkpoint)");
  }
}

void PlannerService::OnHandState(const aurora::hand_state_t& state) {
  if (checkpoint_) MaybeRestore(state);
  hand_utime_ = std::max(hand_utime_, state.utime);
  if (unacked_axis_ >= 0 && state.command_seq == command_seq_) unacked_axis_ = -1;
  if (!episode_.active() && !done_ && options_.autostart()) {
    StartEpisode(state.utime, options_.budget_s());
  }
  episode_.OnHandState(state.utime, state.command_seq, state.segment_done,
                       clock::MonotonicSeconds());
  MaybePlan();
}

void PlannerService::OnObjectPose(const aurora::object_pose_t& pose) {
  if (pose.status == aurora::object_pose_t::STATUS_LOST ||
      pose.status == aurora::object_pose_t::STATUS_INITIALIZING) {
    return;  // no pose to plan on
  }
  PoseSnapshot p;
  p.utime = pose.utime;
  p.keyframes = pose.num_keyframes;
  p.X_CO = wire::FromLcm(pose.X_CO);
  episode_.OnPose(std::move(p));
  MaybePlan();
}

void PlannerService::OnCloud(const aurora::point_cloud_t& cloud) {
  CloudSnapshot c;
  c.utime = cloud.utime;
  c.keyframes_through = cloud.keyframes_through;
  c.num_points = cloud.num_points;
  c.points_O = wire::PointsFromLcm(cloud);
  c.view_dirs_O = wire::ViewDirsFromLcm(cloud);
  episode_.OnCloud(std::move(c));
  MaybePlan();
}

void PlannerService::OnEpisode(const aurora::episode_control_t& control) {
  if (control.command == aurora::episode_control_t::COMMAND_START) {
    // One episode per id (its START is repeated, and the planner hears its own).
    if (!control.episode_id.empty() && control.episode_id == episode_id_) return;
    episode_id_ = control.episode_id;
    done_ = false;
    StartEpisode(std::max(hand_utime_, control.utime),
                 control.budget_s > 0 ? control.budget_s : options_.budget_s(),
                 /*fresh=*/episodes_ > 0);
  } else if (control.command == aurora::episode_control_t::COMMAND_STOP ||
             control.command == aurora::episode_control_t::COMMAND_ABORT) {
    if (episode_.active()) {
      episode_.Stop();
      EndEpisode(hand_utime_);
    }
  }
}

void PlannerService::StartEpisode(int64_t utime, double budget_s, bool fresh) {
  episode_.Start(utime, budget_s, clock::MonotonicSeconds(), fresh);
  bus::ReturnFreeMemory();  // the last episode's cloud and GP are gone
  ++episodes_;
  SaveCheckpoint();
  MaybePlan();
}

void PlannerService::MaybePlan() {
  if (held_) return;  // a decision is with the runner's hook
  const Episode::Step s = episode_.Next(clock::MonotonicSeconds());
  if (s.kind == Episode::Kind::kWait) {
    // The last cloud may have been lost: ask fusion for it again, once a second.
    const double now_s = clock::MonotonicSeconds();
    if (s.waiting_for_cloud && s.waited_s >= options_.cloud_request_after_s() &&
        now_s - last_cloud_request_s_ >= options_.cloud_request_after_s()) {
      aurora::cloud_request_t request{};
      request.utime = clock::WallClockUtime();
      request.requester = "planner";
      request.keyframes_wanted = s.keyframes_wanted;
      context_.bus->Publish(channels::kCloudRequest, request);
      ++cloud_requests_;
      last_cloud_request_s_ = now_s;
    }
    if (episode_.awaiting_plan() && wait_counted_for_step_ != episode_.step()) {
      wait_counted_for_step_ = episode_.step();
      ++waits_for_fusion_;
    }
    return;
  }
  step_info_ = s;
  if (s.fallback != PlanFallback::kNone) {
    ++fallback_plans_;
    context_.status->ReportError("step " + std::to_string(s.step) + ": planned after " +
                                 std::to_string(options_.wait_timeout_s()) +
                                 " s without the data: " + FallbackName(s.fallback) +
                                 " (keyframes wanted " + std::to_string(s.keyframes_wanted) +
                                 ", in the cloud " + std::to_string(s.cloud->keyframes_through) +
                                 ")");
  }
  input_.points_O = s.cloud->points_O;
  input_.view_dirs_O = s.cloud->view_dirs_O;
  if (s.pose) input_.X_WO = input_.X_WC * s.pose->X_CO;
  if (s.kind == Episode::Kind::kEnd) {
    EndEpisode(s.segment_end_utime);
    return;
  }
  const double t0 = clock::MonotonicSeconds();
  input_.step = s.step;
  const Decision d = strategy_->Plan(input_);
  const auto planning_ms = static_cast<float>(1e3 * (clock::MonotonicSeconds() - t0));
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
  const int8_t axis = wire::ToLcm(d.action);
  const Episode::Step& s = step_info_;

  aurora::plan_record_t rec{};
  rec.utime = s.cloud->utime >= 0 ? s.cloud->utime : s.segment_end_utime;
  rec.step = s.step;
  rec.planner = strategy_->name();
  rec.chosen_action = axis;
  rec.num_actions = static_cast<int8_t>(kActions.size());
  for (size_t i = 0; i < kActions.size(); ++i) {
    rec.action.push_back(wire::ToLcm(kActions[i]));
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
  rec.cloud_points = s.cloud->num_points;
  rec.total_ms = planning_ms;
  rec.segment_end_utime = s.segment_end_utime;
  rec.pose_utime = s.pose ? s.pose->utime : -1;
  rec.keyframes_wanted = s.keyframes_wanted;
  rec.keyframes_used = s.cloud->keyframes_through;
  rec.fallback = static_cast<int8_t>(s.fallback);
  for (int k = 0; k < 3; ++k) rec.ray_origin_O[k] = d.ray_origin_O[k];
  rec.ray_radius_m = d.ray_radius_m;
  rec.num_candidates = static_cast<int32_t>(d.candidate_dirs_O.size());
  for (size_t i = 0; i < d.candidate_dirs_O.size(); ++i) {
    const Eigen::Vector3f& u = d.candidate_dirs_O[i];
    rec.candidate_dir_O.push_back({u.x(), u.y(), u.z()});
  }
  rec.candidate_u = d.candidate_U;
  rec.candidate_u_eta = d.candidate_U_eta;
  context_.bus->Publish(channels::kPlan, rec);
  // The hand's clock as last heard: in lockstep the tick it paused at (the segment end), in
  // real time its latest state, so a plan that waited is not refused as stale.
  Command(axis, std::max(s.segment_end_utime, hand_utime_));
}

void PlannerService::ResendUnacknowledged() {
  if (unacked_axis_ < 0 || !episode_.active()) return;
  if (clock::MonotonicSeconds() - unacked_since_s_ < options_.command_retry_s()) return;
  if (resends_of_command_ >= options_.command_retries()) {
    context_.status->ReportError("command seq " + std::to_string(command_seq_) +
                                 " not taken by the hand after " +
                                 std::to_string(resends_of_command_) + " resends; giving up on it");
    unacked_axis_ = -1;
    return;
  }
  ++resends_of_command_;
  ++commands_resent_;
  const int8_t axis = unacked_axis_;
  Command(axis, hand_utime_);
}

void PlannerService::Command(int8_t axis, int64_t utime) {
  aurora::hand_command_t c{};
  c.utime = utime;  // the hand's clock: in lockstep, sim time
  c.seq = ++command_seq_;
  c.source = "planner";
  c.source_session = session_;
  c.axis = axis;
  c.segment_duration_s =
      axis == aurora::hand_command_t::AXIS_STOP ? 0 : options_.segment_duration_s();
  context_.bus->Publish(channels::kHandCommand, c);
  ++commands_;
  if (axis != aurora::hand_command_t::AXIS_STOP) {
    episode_.OnCommanded(c.seq, c.utime);
    if (axis != unacked_axis_) resends_of_command_ = 0;
    unacked_axis_ = axis;
    unacked_since_s_ = clock::MonotonicSeconds();
  }
  SaveCheckpoint();
}

void PlannerService::EndEpisode(int64_t utime) {
  if (on_end_) on_end_(input_);
  done_ = true;  // before the STOP command, whose checkpoint is then the episode's last
  Command(aurora::hand_command_t::AXIS_STOP, utime);
  stop_utime_ = utime;
  stops_sent_ = 0;
  stop_unacked_ = true;
  PublishStop();
}

void PlannerService::RepeatUnansweredStop() {
  if (!stop_unacked_ || clock::MonotonicSeconds() - stop_sent_s_ < options_.stop_retry_s()) return;
  if (stops_sent_ > options_.command_retries()) {
    stop_unacked_ = false;
    context_.status->ReportError("no mesh from fusion after " + std::to_string(stops_sent_) +
                                 " episode STOPs; giving up");
    MaybeStartNextEpisode();
    return;
  }
  ++stops_resent_;
  PublishStop();
}

void PlannerService::MaybeStartNextEpisode() {
  if (!done_ || (options_.episodes() > 0 && episodes_ >= options_.episodes())) return;
  // The next episode starts episode_gap_s after the last hand state, on the hand's clock:
  // every service leaves what is older to the episode that ended.
  const int64_t start_utime =
      hand_utime_ + static_cast<int64_t>(std::llround(1e6 * options_.episode_gap_s()));
  aurora::episode_control_t start{};
  start.utime = start_utime;
  start.seq = episodes_ + 1;
  start.command = aurora::episode_control_t::COMMAND_START;
  start.episode_id = std::to_string(session_) + "-" + std::to_string(episodes_ + 1);
  start.planner = strategy_->name();
  start.budget_s = options_.budget_s();
  start_msg_ = start;
  episode_id_ = start.episode_id;
  done_ = false;
  StartEpisode(start_utime, options_.budget_s(), /*fresh=*/true);
  context_.bus->Publish(channels::kEpisode, start_msg_);
  starts_to_repeat_ = 2;
  start_sent_s_ = clock::MonotonicSeconds();
}

void PlannerService::RepeatStart() {
  constexpr double kStartRepeatPeriod_s = 0.25;
  if (starts_to_repeat_ <= 0 || clock::MonotonicSeconds() - start_sent_s_ < kStartRepeatPeriod_s) {
    return;
  }
  --starts_to_repeat_;
  start_sent_s_ = clock::MonotonicSeconds();
  context_.bus->Publish(channels::kEpisode, start_msg_);
}

void PlannerService::PublishStop() {
  aurora::episode_control_t stop{};
  stop.utime = stop_utime_;
  stop.command = aurora::episode_control_t::COMMAND_STOP;
  stop.planner = strategy_->name();
  stop.budget_s = episode_.budget_s();
  context_.bus->Publish(channels::kEpisode, stop);
  ++stops_sent_;
  stop_sent_s_ = clock::MonotonicSeconds();
}

}  // namespace aurora::planner
