#include "common/bus/service_main.h"
#include "services/hand/hand_service.h"

int main(int argc, char** argv) {
  return aurora::bus::ServiceMain<aurora::hand::HandService, aurora::config::HandOptions>(
      argc, argv,
      {"hand", "hand state on AURORA_HAND_STATE, commands on AURORA_HAND_CMD", "hand.pbtxt"});
}
