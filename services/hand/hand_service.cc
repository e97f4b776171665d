#include "services/hand/hand_service.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "common/bus/channels.h"
#include "common/clock/clock.h"
#include "common/config/config_loader.h"
#include "common/config/state_file.h"
#include "common/wire/axis_wire.h"
#include "common/wire/pose_wire.h"

namespace aurora::hand {
namespace {

// Consistency of the options beyond single-field ranges; returns them.
// @throws config::ConfigError
const config::HandOptions& Checked(const config::HandOptions& o, const std::string& config_path) {
  if (!o.has_clock() || o.clock() == config::HandOptions::CLOCK_UNSPECIFIED) {
    throw config::ConfigError(config_path +
                              ": missing required field 'clock' (one of REAL_TIME, LOCKSTEP)");
  }
  if (o.backend() == config::HandOptions::SIM && o.sim_scene_file().empty()) {
    throw config::ConfigError(config_path +
                              ": missing required field 'sim_scene_file' (backend SIM needs the "
                              "simulated scene, e.g. \"sim_scene.pbtxt\")");
  }
  if (o.backend() != config::HandOptions::SIM && o.clock() != config::HandOptions::REAL_TIME) {
    throw config::ConfigError(config_path + ": field 'clock': a hardware backend (" +
                              config::HandOptions::Backend_Name(o.backend()) +
                              ") runs on the wall clock: REAL_TIME");
  }
  if (o.has_gpio() && o.clock() != config::HandOptions::REAL_TIME) {
    throw config::ConfigError(config_path +
                              ": section 'gpio': the tactile and e-stop lines are read on the "
                              "wall clock: clock must be REAL_TIME");
  }
  if (o.min_segment_duration_s() > o.max_segment_duration_s()) {
    throw config::ConfigError(config_path + ": min_segment_duration_s (" +
                              std::to_string(o.min_segment_duration_s()) +
                              " s) exceeds max_segment_duration_s (" +
                              std::to_string(o.max_segment_duration_s()) + " s)");
  }
  if (o.clock() == config::HandOptions::LOCKSTEP &&
      o.watchdog_timeout_s() <= o.segment_duration_s()) {
    throw config::ConfigError(config_path +
                              ": field 'watchdog_timeout_s': in LOCKSTEP only commands feed the "
                              "watchdog, so it must exceed segment_duration_s (" +
                              std::to_string(o.segment_duration_s()) + " s), got " +
                              std::to_string(o.watchdog_timeout_s()) + " s");
  }
  return o;
}

}  // namespace

HandCommand FromLcm(const aurora::hand_command_t& msg) {
  HandCommand c;
  c.utime = msg.utime;
  c.seq = msg.seq;
  c.source = msg.source;
  c.axis = msg.axis;
  c.segment_duration_s = msg.segment_duration_s;
  c.source_session = msg.source_session;
  return c;
}

void ToLcm(const HandReading& r, aurora::hand_state_t* msg) {
  for (int i = 0; i < sim::kNumJoints; ++i) msg->joint_position_rad[i] = r.joint_position_rad[i];
  for (int i = 0; i < sim::kNumTactile; ++i) msg->tactile[i] = r.tactile[i];
  msg->segment_progress = static_cast<float>(r.segment_progress);
  msg->segment_done = r.segment_done;
  msg->has_truth = r.has_truth;
  wire::ToLcm(r.X_WO_true, msg->utime, &msg->X_WO_true);
  for (int i = 0; i < sim::kNumJoints; ++i) {
    msg->joint_velocity_rad_s[i] = r.joint_velocity_rad_s[i];
    msg->joint_current_a[i] = r.joint_current_a[i];
    msg->joint_target_rad[i] = r.joint_target_rad[i];
    msg->servo_error[i] = static_cast<int8_t>(r.servo_error[i]);
    msg->servo_hardware_error[i] = static_cast<int8_t>(r.servo_hardware_error[i]);
  }
  msg->reading_fresh = r.reading_fresh;
  msg->reads_failed = r.reads_failed;
  msg->reads_stale = r.reads_stale;
  msg->hardware_status = r.hardware_status;
}

HandService::HandService(const config::HandOptions& options, const bus::ServiceContext& context)
    : options_(Checked(options, context.config_path)),
      context_(context),
      safety_(options),
      backend_(MakeHandBackend(options, context.config_path)),
      gpio_(options.has_gpio() ? std::make_unique<GpioTactile>(options.gpio(), context.config_path)
                               : nullptr),
      period_s_(1.0 / options.control_rate_hz()),
      commands_received_(context.status->Counter("commands_received")),
      commands_accepted_(context.status->Counter("commands_accepted")),
      commands_refused_(context.status->Counter("commands_refused")),
      watchdog_stops_(context.status->Counter("watchdog_stops")),
      lockstep_timeouts_(context.status->Counter("lockstep_timeouts")),
      ticks_(context.status->Counter("ticks")),
      reads_failed_(context.status->Counter("reads_failed")),
      reads_stale_(context.status->Counter("reads_stale")),
      states_published_(context.status->Counter("states_published")),
      restored_(context.status->Counter("restored_from_checkpoint")),
      checkpoint_writes_(context.status->Counter("checkpoint_writes")),
      checkpoint_bytes_(context.status->Counter("checkpoint_bytes")),
      recoveries_(context.status->Counter("recoveries")),
      recoveries_failed_(context.status->Counter("recoveries_failed")) {
  for (int i = 1; i < kNumRefusals; ++i) {
    refused_by_reason_[i] =
        &context.status->Counter(std::string("refused_") + RefusalName(static_cast<Refusal>(i)));
  }
  if (const std::string dir = config::RunDir(); !dir.empty()) {
    checkpoint_path_ = dir + "/hand_state.pbtxt";
    MaybeRestore();
  }
  context_.bus->Subscribe<aurora::hand_command_t>(
      channels::kHandCommand, [this](const aurora::hand_command_t& c) { OnCommand(c); });
  if (lockstep()) {
    context_.bus->Subscribe<aurora::object_pose_t>(
        channels::kObjectPose, [this](const aurora::object_pose_t& p) { OnPose(p); });
  } else {
    context_.bus->Subscribe<aurora::service_status_t>(
        channels::kStatus, [this](const aurora::service_status_t& s) { OnHeartbeat(s); });
  }
  waiting_for_.insert(options_.start_after().begin(), options_.start_after().end());
  if (waiting_for_.empty()) {
    StartClock();
  } else {
    context_.bus->Subscribe<aurora::service_status_t>(
        channels::kStatus, [this](const aurora::service_status_t& s) { OnStartHeartbeat(s); });
    timer_ = context_.loop->AddOneShot(options_.start_timeout_s(), [this] {
      std::lock_guard<std::recursive_mutex> lock(mutex_);
      if (waiting_for_.empty()) return;
      std::string missing;
      for (const std::string& s : waiting_for_) missing += (missing.empty() ? "" : ", ") + s;
      const std::string why = "no heartbeat from " + missing + " within " +
                              std::to_string(options_.start_timeout_s()) + " s; starting anyway";
      context_.status->ReportError(why);
      std::fprintf(stderr, "[hand] %s\n", why.c_str());
      waiting_for_.clear();
      StartClock();
    });
  }
  if (gpio_ && gpio_->has_estop()) {
    gpio_->SetEstopCallback([this](int64_t seen_steady_us) { OnEstopTrip(seen_steady_us); });
  }
}

void HandService::MaybeRestore() {
  config::HandCheckpoint c;
  std::string error;
  if (!config::LoadStateText(checkpoint_path_, &c, &error)) {
    if (!error.empty()) context_.status->ReportError(error + "; starting afresh");
    return;
  }
  SafetyLayer::State safety;
  safety.mode = static_cast<HandMode>(c.mode());
  safety.stop_reason = c.stop_reason();
  safety.active_source = c.active_source();
  for (const auto& src : c.sources()) {
    if (src.has_last_seq()) safety.last_seq[src.name()] = src.last_seq();
    if (src.has_session()) safety.last_session[src.name()] = src.session();
  }
  if (c.has_sim()) {
    if (!backend_->SimState() || c.x_wo_p_m_size() != 3 || c.x_wo_q_wxyz_size() != 4 ||
        c.axis_w_size() != 3) {
      context_.status->ReportError(checkpoint_path_ +
                                   ": the sim's state does not fit this backend; starting afresh");
      return;
    }
    sim::ObjectMotion::State m;
    m.X_WO.setIdentity();
    m.X_WO.translation() = Eigen::Vector3d(c.x_wo_p_m(0), c.x_wo_p_m(1), c.x_wo_p_m(2));
    m.X_WO.linear() =
        Eigen::Quaterniond(c.x_wo_q_wxyz(0), c.x_wo_q_wxyz(1), c.x_wo_q_wxyz(2), c.x_wo_q_wxyz(3))
            .normalized()
            .toRotationMatrix();
    m.axis = static_cast<sim::Axis>(c.motion_axis());
    m.rotating = c.rotating();
    m.done = c.done();
    m.elapsed_s = c.elapsed_s();
    m.duration_s = c.duration_s();
    m.axis_W = Eigen::Vector3d(c.axis_w(0), c.axis_w(1), c.axis_w(2));
    m.rate_rad_s = c.rate_rad_s();
    m.next_slip_in_s = c.next_slip_in_s();
    m.slip_count = c.slip_count();
    m.rng = c.rng_state();
    m.rng_seed = c.rng_seed();
    m.rng_draws = c.has_rng_draws() ? c.rng_draws() : -1;
    try {
      backend_->RestoreSimState(m);
    } catch (const std::invalid_argument& e) {
      context_.status->ReportError(checkpoint_path_ + ": " + e.what() + "; starting afresh");
      return;
    }
  }
  safety_.Restore(safety, NowUtime());
  command_seq_ = c.command_seq();
  command_axis_ = static_cast<int8_t>(c.command_axis());
  seq_ = c.state_seq();
  if (lockstep() && c.tick() > 0) first_tick_ = c.tick();
  ++restored_;
  const HandReading& r = backend_->reading();
  std::fprintf(stderr, "[hand] carrying on from %s: command %lld, %s%s\n", checkpoint_path_.c_str(),
               static_cast<long long>(command_seq_),
               r.rotating ? "segment in progress at " : (r.segment_done ? "segment done" : "idle"),
               r.rotating
                   ? (std::to_string(static_cast<int>(100 * r.segment_progress)) + " %").c_str()
                   : "");
}

void HandService::SaveCheckpoint() {
  if (checkpoint_path_.empty()) return;
  config::HandCheckpoint c;
  const SafetyLayer::State safety = safety_.Save();
  std::map<std::string, config::HandCheckpoint::Source*> by_name;
  auto source = [&](const std::string& name) {
    auto& s = by_name[name];
    if (s == nullptr) {
      s = c.add_sources();
      s->set_name(name);
    }
    return s;
  };
  for (const auto& [name, seq] : safety.last_seq) source(name)->set_last_seq(seq);
  for (const auto& [name, session] : safety.last_session) source(name)->set_session(session);
  c.set_mode(static_cast<int32_t>(safety.mode));
  c.set_stop_reason(safety.stop_reason);
  c.set_active_source(safety.active_source);
  c.set_command_seq(command_seq_);
  c.set_command_axis(command_axis_);
  c.set_state_seq(seq_);
  c.set_tick(tick_);
  if (const std::optional<sim::ObjectMotion::State> m = backend_->SimState()) {
    c.set_has_sim(true);
    const Eigen::Vector3d p = m->X_WO.translation();
    const Eigen::Quaterniond q(m->X_WO.rotation());
    for (int k = 0; k < 3; ++k) c.add_x_wo_p_m(p[k]);
    c.add_x_wo_q_wxyz(q.w());
    c.add_x_wo_q_wxyz(q.x());
    c.add_x_wo_q_wxyz(q.y());
    c.add_x_wo_q_wxyz(q.z());
    c.set_motion_axis(static_cast<int32_t>(m->axis));
    c.set_rotating(m->rotating);
    c.set_done(m->done);
    c.set_elapsed_s(m->elapsed_s);
    c.set_duration_s(m->duration_s);
    for (int k = 0; k < 3; ++k) c.add_axis_w(m->axis_W[k]);
    c.set_rate_rad_s(m->rate_rad_s);
    c.set_next_slip_in_s(m->next_slip_in_s);
    c.set_slip_count(m->slip_count);
    if (m->rng.empty()) {
      c.set_rng_seed(m->rng_seed);
      c.set_rng_draws(m->rng_draws);
    } else {
      c.set_rng_state(m->rng);
    }
  }
  // Written only when something in it changed (the wall-clock stamp aside).
  std::string content = c.SerializeAsString();
  if (content == last_checkpoint_) return;
  c.set_written_utime(clock::WallClockUtime());
  std::string error;
  if (!config::SaveStateText(checkpoint_path_, c, &error)) {
    context_.status->ReportError(error + " (the hand checkpoint)");
    return;
  }
  last_checkpoint_ = std::move(content);
  ++checkpoint_writes_;
  std::error_code size_error;
  const auto bytes = std::filesystem::file_size(checkpoint_path_, size_error);
  if (!size_error) checkpoint_bytes_ += static_cast<int64_t>(bytes);
}

void HandService::StartClock() {
  if (lockstep()) {
    timer_ = context_.loop->AddOneShot(0.0, [this] { PublishFirstTick(); });
  } else {
    timer_ = context_.loop->AddPeriodic(period_s_, [this] { RealTimeTick(); });
  }
}

HandService::~HandService() {
  if (gpio_) gpio_->SetEstopCallback(nullptr);  // (waits for a call in progress)
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  context_.loop->Cancel(timer_);
  context_.loop->Cancel(timeout_timer_);
}

int64_t HandService::TickUtime(int64_t tick) const {
  return options_.sim_start_utime() +
         std::llround(static_cast<double>(tick) * 1e6 / options_.control_rate_hz());
}

int64_t HandService::NowUtime() const {
  if (!lockstep()) return clock::WallClockUtime();
  return TickUtime(tick_ < 0 ? 0 : tick_);
}

void HandService::OnCommand(const aurora::hand_command_t& msg) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  ++commands_received_;
  const HandCommand command = FromLcm(msg);
  const Verdict verdict = safety_.Submit(command, NowUtime());
  if (verdict.accepted) {
    command_seq_ = command.seq;
    command_axis_ = static_cast<int8_t>(command.axis);
    if (command.axis == aurora::hand_command_t::AXIS_STOP) {
      backend_->Stop();
      if (safety_.mode() == HandMode::kFault) {
        for (const std::string& op : options_.operator_sources()) {
          if (op == command.source) {
            TryRecover("STOP from '" + command.source + "'");
            break;
          }
        }
      }
    } else {
      backend_->StartSegment(static_cast<sim::Axis>(command.axis), verdict.segment_duration_s);
    }
  } else {
    context_.status->ReportError("refused " + verdict.why);
  }
  SyncCounters();
  SaveCheckpoint();
  if (lockstep()) {
    pending_ = true;  // the next tick shows the outcome, even of a refusal
    MaybeAdvanceLockstep();
  }
}

void HandService::OnHeartbeat(const aurora::service_status_t& msg) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (msg.state == aurora::service_status_t::STATE_STOPPING ||
      msg.state == aurora::service_status_t::STATE_FAULT) {
    return;  // a source on its way out is no longer in command
  }
  safety_.OnHeartbeat(msg.service, NowUtime());
}

void HandService::EngageEstop(const std::string& reason) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  safety_.EngageEstop(reason);
  backend_->Stop();
  context_.status->ReportError(safety_.stop_reason());
  if (lockstep()) {
    pending_ = true;
    MaybeAdvanceLockstep();
  }
}

void HandService::ReleaseEstop() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (!safety_.ReleaseEstop()) return;
  if (lockstep()) {
    pending_ = true;
    MaybeAdvanceLockstep();
  }
}

HandMode HandService::mode() const {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  return safety_.mode();
}

void HandService::OnEstopTrip(int64_t seen_steady_us) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  // (A FAULT outranks the e-stop: the hand is already stopped.)
  if (safety_.mode() == HandMode::kEstop || safety_.mode() == HandMode::kFault) return;
  safety_.EngageEstop((gpio_ ? gpio_->estop_description() : std::string("e-stop line")) +
                      " engaged");
  backend_->StopNow();
  const int64_t now = clock::MonotonicUs();
  last_estop_stopped_steady_us_ = now;
  last_estop_latency_us_ = now - seen_steady_us;
  estop_from_line_ = true;
  estop_report_pending_ = true;
  if (gpio_) rearm_presses_seen_ = gpio_->snapshot().rearm_presses;
}

void HandService::Advance(int64_t now_utime) {
  if (safety_.CheckWatchdog(now_utime)) {
    backend_->Stop();
    command_axis_ = aurora::hand_command_t::AXIS_STOP;
    context_.status->ReportError(safety_.stop_reason());
  }
  const bool was_rotating = backend_->reading().rotating;
  backend_->Step(period_s_);
  const HandReading& r = backend_->reading();
  if (was_rotating && r.segment_done) safety_.OnSegmentDone();
  if (!r.fault.empty() && safety_.mode() != HandMode::kFault) {
    safety_.SetFault(r.fault);
    backend_->Stop();
    context_.status->ReportError(safety_.stop_reason());
  }
  ++ticks_;
  SyncCounters();
}

void HandService::PollGpio() {
  if (estop_report_pending_) {  // tripped between ticks on the reader's thread
    estop_report_pending_ = false;
    context_.status->ReportError(safety_.stop_reason());
  }
  if (!gpio_) return;
  const GpioSnapshot s = gpio_->snapshot();
  if (gpio_->has_estop()) {
    // (A FAULT outranks the e-stop: the hand is already stopped.)
    if (s.estop_engaged && safety_.mode() != HandMode::kEstop &&
        safety_.mode() != HandMode::kFault) {
      // The reader's callback normally stopped the hand already; this catches a line engaged
      // at start-up.
      EngageEstop(gpio_->estop_description() + " engaged");
      estop_from_line_ = true;
      last_estop_stopped_steady_us_ = clock::MonotonicUs();
      last_estop_latency_us_ = clock::MonotonicUs() - s.estop_engaged_steady_us;
      rearm_presses_seen_ = s.rearm_presses;
    } else if (!s.estop_engaged && safety_.mode() == HandMode::kEstop && estop_from_line_) {
      ReleaseEstop();  // STOPPED: a STOP command or the re-arm line re-arms
      estop_from_line_ = false;
      rearm_presses_seen_ = s.rearm_presses;  // presses while engaged do not count
    }
  }
  if (s.rearm_presses != rearm_presses_seen_) {
    rearm_presses_seen_ = s.rearm_presses;
    if (safety_.mode() == HandMode::kFault) {
      TryRecover("the re-arm line");
    } else if (safety_.mode() == HandMode::kStopped) {
      HandCommand rearm;
      rearm.utime = NowUtime();
      rearm.seq = ++rearm_seq_;
      rearm.source = "gpio-rearm";
      rearm.axis = aurora::hand_command_t::AXIS_STOP;
      if (safety_.Submit(rearm, NowUtime()).accepted) backend_->Stop();
    }
  }
}

void HandService::TryRecover(const std::string& who) {
  bool holding = false;
  const sim::TactileVector touch = gpio_ ? gpio_->snapshot().touch : backend_->reading().tactile;
  for (bool t : touch) holding = holding || t;
  const std::string why = backend_->Recover(holding);
  if (why.empty() && backend_->reading().fault.empty()) {
    safety_.ClearFault();
    ++recoveries_;
    std::fprintf(stderr, "[hand] recovered from the fault on the request of %s\n", who.c_str());
  } else {
    ++recoveries_failed_;
    const std::string msg = "recovery requested by " + who + " failed: " + why;
    // Still FAULT; the state's fault_reason now says why the recovery failed, and the fault.
    const std::string fault = backend_->reading().fault;
    safety_.SetFault(msg + (fault.empty() || why.find(fault) != std::string::npos
                                ? std::string()
                                : " (the fault: " + fault + ")"));
    context_.status->ReportError(msg);
    std::fprintf(stderr, "[hand] %s\n", msg.c_str());
  }
  SyncCounters();
  SaveCheckpoint();
}

void HandService::RealTimeTick() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  const int64_t now = clock::WallClockUtime();
  PollGpio();
  Advance(now);
  PublishState(now, -1);
}

void HandService::PublishFirstTick() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  tick_ = first_tick_;
  acked_ = false;
  pending_ = false;
  PublishState(TickUtime(tick_), tick_);
  ArmLockstepTimeout();
  MaybeAdvanceLockstep();  // a command may already have come
}

void HandService::OnStartHeartbeat(const aurora::service_status_t& msg) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (waiting_for_.empty()) return;
  waiting_for_.erase(msg.service);
  if (!waiting_for_.empty()) return;
  context_.loop->Cancel(timer_);
  StartClock();
}

void HandService::OnPose(const aurora::object_pose_t& msg) {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (tick_ < 0 || acked_ || msg.utime < TickUtime(tick_)) return;
  acked_ = true;
  context_.loop->Cancel(timeout_timer_);
  MaybeAdvanceLockstep();
}

void HandService::MaybeAdvanceLockstep() {
  if (tick_ < 0 || !acked_) return;
  if (!backend_->reading().rotating && !pending_) return;  // wait for a command
  // The watchdog and the motion cover [t_k, t_k+1].
  Advance(TickUtime(tick_));
  ++tick_;
  acked_ = false;
  pending_ = false;
  PublishState(TickUtime(tick_), tick_);
  ArmLockstepTimeout();
}

void HandService::ArmLockstepTimeout() {
  context_.loop->Cancel(timeout_timer_);
  timeout_timer_ =
      context_.loop->AddOneShot(options_.lockstep_timeout_s(), [this] { OnLockstepTimeout(); });
}

void HandService::OnLockstepTimeout() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  if (acked_) return;
  ++lockstep_timeouts_;
  std::ostringstream why;
  why << "lockstep: frame of tick " << tick_ << " (utime " << TickUtime(tick_)
      << ") not consumed within " << options_.lockstep_timeout_s() << " s (no object_pose_t on "
      << channels::kObjectPose << ") — is the camera or the tracker running? Going on without it.";
  context_.status->ReportError(why.str());
  std::fprintf(stderr, "[hand] %s\n", why.str().c_str());
  acked_ = true;
  MaybeAdvanceLockstep();
}

void HandService::PublishState(int64_t utime, int64_t tick) {
  const HandReading& r = backend_->reading();
  aurora::hand_state_t state{};
  state.utime = utime;
  state.seq = seq_++;
  state.mode = static_cast<int8_t>(safety_.mode());
  state.backend = backend_->name();
  ToLcm(r, &state);
  if (gpio_) {
    const GpioSnapshot g = gpio_->snapshot();
    for (int i = 0; i < sim::kNumTactile; ++i) state.tactile[i] = g.touch[i];
  }
  state.axis = r.rotating || r.segment_done ? command_axis_ : aurora::hand_command_t::AXIS_STOP;
  state.command_seq = command_seq_;
  state.commands_refused = static_cast<int32_t>(safety_.refused());
  state.last_refusal = safety_.last_refusal();
  state.fault_reason = safety_.stop_reason();
  state.tick = tick;
  if (context_.bus->Publish(channels::kHandState, state)) ++states_published_;
  SaveCheckpoint();
}

void HandService::SyncCounters() {
  commands_accepted_ = safety_.accepted();
  commands_refused_ = safety_.refused();
  for (int i = 1; i < kNumRefusals; ++i)
    *refused_by_reason_[i] = safety_.refused(static_cast<Refusal>(i));
  watchdog_stops_ = safety_.watchdog_stops();
  reads_failed_ = backend_->reading().reads_failed;
  reads_stale_ = backend_->reading().reads_stale;
}

}  // namespace aurora::hand
