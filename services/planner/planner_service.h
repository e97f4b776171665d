#pragma once

#include "aurora/episode_control_t.hpp"
#include "aurora/hand_state_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "common/bus/service_context.h"
#include "services/planner/proto/planner_options.pb.h"

namespace aurora::planner {

// The planner service: listens to the fused cloud, the hand state and episode control.
// Strategies (Ray-GPIS and the baselines) and the episode logic are not built yet: it
// counts what it hears.
class PlannerService {
 public:
  PlannerService(const config::PlannerOptions& options, const bus::ServiceContext& context);

 private:
  const config::PlannerOptions options_;
  bus::ServiceContext context_;
  int64_t& clouds_received_;
  int64_t& hand_states_received_;
  int64_t& episode_commands_received_;
};

}  // namespace aurora::planner
