#pragma once

#include <cstdint>

#include "aurora/hand_command_t.hpp"
#include "aurora/hand_state_t.hpp"
#include "common/bus/service_context.h"
#include "services/hand/proto/hand_options.pb.h"

namespace aurora::hand {

// The hand service: publishes hand_state_t on AURORA_HAND_STATE at control_rate_hz and
// receives hand_command_t on AURORA_HAND_CMD. The sim motion backend and the safety layer
// (command validation, watchdog) are not built yet: the hand stays IDLE and counts commands.
class HandService {
 public:
  HandService(const config::HandOptions& options, const bus::ServiceContext& context);
  ~HandService();

 private:
  void OnCommand(const aurora::hand_command_t& command);
  void PublishState();

  const config::HandOptions options_;
  bus::ServiceContext context_;
  bus::EventLoop::TimerId timer_ = 0;
  int64_t seq_ = 0;
  int64_t& commands_received_;
  int64_t& states_published_;
};

}  // namespace aurora::hand
