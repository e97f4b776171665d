#pragma once

#include <memory>

#include "common/mesh/object_library.h"
#include "common/sim/sim_scene.h"
#include "services/camera/core/camera_source.h"
#include "services/camera/core/sim_renderer.h"

namespace aurora::camera {

// The simulated rig as a camera: the scene's object held by the hand model, rendered at the
// pose and joints the hand reports (before the first hand state: the object at rest in the
// hold pose).
class SimSource : public CameraSource {
 public:
  SimSource(const config::Rig& rig, sim::SimScene scene, const config::SimCameraOptions& options);

  bool Next(int64_t seq, const std::optional<HandSnapshot>& hand, uint64_t noise_seed,
            CameraFrame* out) override;
  SourceKind kind() const override;
  uint64_t seed() const override { return scene_.seed; }

  const mesh::ObjectModel& object() const { return scene_.object; }
  const sim::HandModel& hand_model() const { return *hand_model_; }
  HandSnapshot RestingHand() const;

 private:
  sim::SimScene scene_;
  std::unique_ptr<sim::HandModel> hand_model_;
  std::unique_ptr<SimRenderer> renderer_;
  SimFrame frame_;  // reused buffers
};

}  // namespace aurora::camera
