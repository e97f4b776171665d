#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "common/config/rig_calibration.h"
#include "common/image/image.h"
#include "common/sim/hand_model.h"
#include "services/camera/proto/camera_options.pb.h"

namespace aurora::camera {

// One frame from a source, in plain buffers (no bus types).
struct CameraFrame {
  config::CameraModel camera;  // intrinsics of colour and depth (registered)
  image::Rgb8 color;
  image::Depth16 depth;
  std::optional<image::Mask8> mask;       // sim truth, or the dataset's masks/
  std::optional<Eigen::Isometry3d> X_CO;  // sim truth
};

// What the hand reports, for sources that render the hand and the object (sim).
struct HandSnapshot {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  sim::JointVector q{};
};

// What produced a frame (the camera adapter maps it to rgbd_frame_t SOURCE_*).
enum class SourceKind : int8_t { kSim = 1, kDataset = 2, kDevice = 3, kTestPattern = 4 };

// A camera source: the test pattern, the simulated rig, a recorded dataset (a device later).
class CameraSource {
 public:
  virtual ~CameraSource() = default;
  // Frame number `seq`; `hand` is the latest hand state (sim), `noise_seed` this frame's
  // seed. Returns false when the source has no frame `seq` (end of a dataset).
  virtual bool Next(int64_t seq, const std::optional<HandSnapshot>& hand, uint64_t noise_seed,
                    CameraFrame* out) = 0;
  virtual SourceKind kind() const = 0;
  // Frames available (-1: unlimited).
  virtual int64_t size() const { return -1; }
  // The seed of the source's randomness (sim: the scene's), 0 for deterministic sources.
  virtual uint64_t seed() const { return 0; }
};

// The source the options name. `config_path` resolves relative paths.
// @throws config::ConfigError for a bad scene, mesh, dataset or calibration.
std::unique_ptr<CameraSource> MakeCameraSource(const config::CameraOptions& options,
                                               const std::string& config_path,
                                               const config::Rig& rig);

}  // namespace aurora::camera
