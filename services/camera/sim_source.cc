#include "services/camera/sim_source.h"

#include "aurora/rgbd_frame_t.hpp"
#include "common/config/config_loader.h"

namespace aurora::camera {

SimSource::SimSource(const config::Rig& rig, const config::SimSceneOptions& scene,
                     const std::string& scene_path, const config::SimCameraOptions& options) {
  try {
    object_ = mesh::MakeObject(config::ResolveConfigPath(scene_path, scene.object()),
                               scene.object_size_m());
  } catch (const mesh::MeshError& e) {
    throw config::ConfigError(scene_path + ": field 'object': " + e.what());
  }
  double radius = 0;
  for (const Eigen::Vector3f& p : object_.mesh.vertices) radius = std::max(radius, double(p.norm()));
  hand_model_ = std::make_unique<sim::HandModel>(radius);
  if (scene.has_q_wo_initial()) {
    const auto& q = scene.q_wo_initial();
    q_WO_initial_ = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
  }
  renderer_ = std::make_unique<SimRenderer>(rig, object_, *hand_model_, options);
}

int8_t SimSource::kind() const { return aurora::rgbd_frame_t::SOURCE_SIM; }

HandSnapshot SimSource::RestingHand() const {
  HandSnapshot h;
  h.X_WO.setIdentity();
  h.X_WO.linear() = q_WO_initial_.toRotationMatrix();
  h.X_WO.translation() = hand_model_->ObjectCenter_W();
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
