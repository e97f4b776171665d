#include "common/bus/service_main.h"
#include "services/fusion/fusion_service.h"

int main(int argc, char** argv) {
  return aurora::bus::ServiceMain<aurora::fusion::FusionService, aurora::config::FusionOptions>(
      argc, argv,
      {"fusion", "keyframes into the fused cloud on AURORA_FUSED_CLOUD", "fusion.pbtxt"});
}
