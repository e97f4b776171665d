#include "services/hand/hand_service.h"

#include "common/bus/channels.h"
#include "common/bus/clock.h"

namespace aurora::hand {

HandService::HandService(const config::HandOptions& options, const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      commands_received_(context.status->Counter("commands_received")),
      states_published_(context.status->Counter("states_published")) {
  context_.bus->Subscribe<aurora::hand_command_t>(
      channels::kHandCommand, [this](const aurora::hand_command_t& c) { OnCommand(c); });
  timer_ = context_.loop->AddPeriodic(1.0 / options_.control_rate_hz(), [this] { PublishState(); });
}

HandService::~HandService() { context_.loop->Cancel(timer_); }

void HandService::OnCommand(const aurora::hand_command_t&) { ++commands_received_; }

void HandService::PublishState() {
  aurora::hand_state_t state{};
  state.utime = bus::WallClockUtime();
  state.seq = seq_++;
  state.mode = aurora::hand_state_t::MODE_IDLE;
  state.backend = "sim";
  state.axis = aurora::hand_command_t::AXIS_STOP;
  state.command_seq = -1;
  state.X_WO_true.q_AB_wxyz[0] = 1.0;
  state.tick = -1;
  if (context_.bus->Publish(channels::kHandState, state)) ++states_published_;
}

}  // namespace aurora::hand
