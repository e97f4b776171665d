#include "services/planner/planner_service.h"

#include "common/bus/channels.h"

namespace aurora::planner {

PlannerService::PlannerService(const config::PlannerOptions& options,
                               const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      clouds_received_(context.status->Counter("clouds_received")),
      hand_states_received_(context.status->Counter("hand_states_received")),
      episode_commands_received_(context.status->Counter("episode_commands_received")) {
  context_.bus->Subscribe<aurora::point_cloud_t>(
      channels::kFusedCloud, [this](const aurora::point_cloud_t&) { ++clouds_received_; });
  context_.bus->Subscribe<aurora::hand_state_t>(
      channels::kHandState, [this](const aurora::hand_state_t&) { ++hand_states_received_; });
  context_.bus->Subscribe<aurora::episode_control_t>(
      channels::kEpisode,
      [this](const aurora::episode_control_t&) { ++episode_commands_received_; });
}

}  // namespace aurora::planner
