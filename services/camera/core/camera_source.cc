#include "services/camera/core/camera_source.h"

#include "common/config/config_loader.h"
#include "services/camera/core/dataset_source.h"
#include "services/camera/core/sim_source.h"
#include "services/camera/core/test_pattern_source.h"

namespace aurora::camera {

std::unique_ptr<CameraSource> MakeCameraSource(const config::CameraOptions& options,
                                               const std::string& config_path,
                                               const config::Rig& rig) {
  if (options.clock() == config::CameraOptions::LOCKSTEP &&
      options.source() != config::CameraOptions::SIM) {
    throw config::ConfigError(
        config_path + ": field 'clock' = LOCKSTEP needs source: SIM (the hand is the clock)");
  }
  switch (options.source()) {
    case config::CameraOptions::TEST_PATTERN:
      return std::make_unique<TestPatternSource>(rig.camera, options.test_pattern().num_frames());
    case config::CameraOptions::SIM: {
      if (!options.has_sim()) {
        throw config::ConfigError(config_path +
                                  ": source: SIM needs a 'sim { sim_scene_file: ... }' block");
      }
      return std::make_unique<SimSource>(
          rig,
          sim::LoadSimScene(config::ResolveConfigPath(config_path, options.sim().sim_scene_file())),
          options.sim());
    }
    case config::CameraOptions::DATASET:
      if (!options.has_dataset()) {
        throw config::ConfigError(config_path +
                                  ": source: DATASET needs a 'dataset { folder: ... }' block");
      }
      return std::make_unique<DatasetSource>(
          config::ResolveConfigPath(config_path, options.dataset().folder()), options.dataset());
    default:
      throw config::ConfigError(config_path + ": field 'source' is unspecified");
  }
}

}  // namespace aurora::camera
