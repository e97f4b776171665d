#include "common/bus/service_main.h"
#include "services/camera/camera_service.h"

int main(int argc, char** argv) {
  return aurora::bus::ServiceMain<aurora::camera::CameraService, aurora::config::CameraOptions>(
      argc, argv,
      {"camera", "RGB-D frames from the configured source on AURORA_RGBD", "camera.pbtxt"});
}
