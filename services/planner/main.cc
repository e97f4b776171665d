#include "common/bus/service_main.h"
#include "services/planner/planner_service.h"

int main(int argc, char** argv) {
  return aurora::bus::ServiceMain<aurora::planner::PlannerService, aurora::config::PlannerOptions>(
      argc, argv,
      {"planner", "next-best rotation on AURORA_HAND_CMD, plan records on AURORA_PLAN",
       "planner.pbtxt"});
}
