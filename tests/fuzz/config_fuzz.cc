// libFuzzer target: the strict config parser (protobuf text + field rules) on every options
// message a service or tool loads. The first byte picks the message. Anything but a
// ConfigError (a crash, another exception) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/config/config_loader.h"
#include "common/proto/rig_calibration.pb.h"
#include "common/proto/sim_scene.pb.h"
#include "services/camera/proto/camera_options.pb.h"
#include "services/fusion/proto/fusion_options.pb.h"
#include "services/hand/proto/hand_options.pb.h"
#include "services/planner/proto/planner_options.pb.h"
#include "services/tracker/proto/tracker_options.pb.h"

namespace {

template <class M>
void Parse(const std::string& text) {
  M m;
  try {
    aurora::config::ParseConfigText(text, "fuzz.pbtxt", &m);
  } catch (const aurora::config::ConfigError&) {
    // the expected outcome for garbage
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > (1 << 16)) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  switch (data[0] % 7) {
    case 0:
      Parse<aurora::config::CameraOptions>(text);
      break;
    case 1:
      Parse<aurora::config::HandOptions>(text);
      break;
    case 2:
      Parse<aurora::config::TrackerOptions>(text);
      break;
    case 3:
      Parse<aurora::config::FusionOptions>(text);
      break;
    case 4:
      Parse<aurora::config::PlannerOptions>(text);
      break;
    case 5:
      Parse<aurora::config::RigCalibration>(text);
      break;
    default:
      Parse<aurora::config::SimSceneOptions>(text);
      break;
  }
  return 0;
}
