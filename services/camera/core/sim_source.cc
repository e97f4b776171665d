#include "services/camera/core/sim_source.h"

namespace aurora::camera {

SimSource::SimSource(const config::Rig& rig, sim::SimScene scene,
                     const config::SimCameraOptions& options)
    : scene_(std::move(scene)),
      hand_model_(std::make_unique<sim::HandModel>(scene_.object_radius_m)),
      renderer_(std::make_unique<SimRenderer>(rig, scene_.object, *hand_model_, options)) {}

SourceKind SimSource::kind() const { return SourceKind::kSim; }

HandSnapshot SimSource::RestingHand() const {
  HandSnapshot h;
  h.X_WO = scene_.X_WO_initial;
  h.q = hand_model_->HoldJoints();
  return h;
}

bool SimSource::Next(int64_t, const std::optional<HandSnapshot>& hand, uint64_t noise_seed,
                     CameraFrame* out) {
  const HandSnapshot h = hand ? *hand : RestingHand();
  renderer_->Render(h.X_WO, h.q, noise_seed, &frame_);
  out->camera = renderer_->rig().camera;
  out->color = frame_.color;
  out->depth = frame_.depth;
  out->mask = frame_.mask;
  out->X_CO = frame_.X_CO;
  return true;
}

}  // namespace aurora::camera
