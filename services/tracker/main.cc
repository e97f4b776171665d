#include "common/bus/service_main.h"
#include "services/tracker/tracker_service.h"

int main(int argc, char** argv) {
  return aurora::bus::ServiceMain<aurora::tracker::TrackerService, aurora::config::TrackerOptions>(
      argc, argv,
      {"tracker", "object pose per RGB-D frame on AURORA_OBJECT_POSE", "tracker.pbtxt"});
}
