#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "common/config/rig_calibration.h"
#include "common/image/image.h"
#include "common/mesh/object_library.h"
#include "common/sim/hand_model.h"
#include "services/camera/core/depth_noise.h"
#include "services/camera/core/solid_texture.h"
#include "services/camera/proto/camera_options.pb.h"

namespace aurora::camera {

// One rendered RGB-D frame with its truth.
struct SimFrame {
  image::Rgb8 color;
  image::Depth16 depth;             // measured: noise, dropouts, flying pixels, 1 mm steps
  image::Mask8 mask;                // 255 where the object is the first surface hit (truth)
  std::vector<float> true_depth_m;  // noise-free depth of the first surface, 0 = nothing
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  PixelRect rect;  // the pixels ray cast this frame (object and hand)
};

// The simulated RGB-D camera: ray casts the object (an Embree instance at X_CO) and the
// hand's links (boxes, moved every frame) through a pinhole model of the rig camera, in
// front of a static textured wall. Colour is the object's solid texture with Lambert
// shading from a lamp at the camera; depth goes through DepthNoiseModel. Only the pixels
// that can see the object or the hand are ray cast; the wall is precomputed. Single-threaded
// and deterministic: a frame is a pure function of (pose, joints, seed).
class SimRenderer {
 public:
  SimRenderer(const config::Rig& rig, const mesh::ObjectModel& object, const sim::HandModel& hand,
              const config::SimCameraOptions& options);
  ~SimRenderer();
  SimRenderer(const SimRenderer&) = delete;
  SimRenderer& operator=(const SimRenderer&) = delete;

  // X_WO: the object in the hand frame; q: the hand's joints; noise_seed: this frame's seed.
  // `out`'s buffers are reused: a frame Render filled before must still be as Render left it
  // outside its `rect` (the wall), which holds for a frame passed back unchanged.
  void Render(const Eigen::Isometry3d& X_WO, const sim::JointVector& q, uint64_t noise_seed,
              SimFrame* out);

  const config::Rig& rig() const { return rig_; }

 private:
  struct Embree;

  void BuildBackground();
  // Render's steps: the object at X_CO and the hand's links in the Embree scene; the wall
  // back in the previous frame's rect; the rect that can see the object or the hand; per
  // row of it, the ray cast and the shading of what the rays hit (colour, truth, incidence).
  void PlaceScene(const Eigen::Isometry3d& X_CO, const std::vector<sim::Box>& links_W);
  void RestoreWall(uint64_t noise_seed, SimFrame* out) const;
  PixelRect VisibleRect(const Eigen::Isometry3d& X_CO, const std::vector<sim::Box>& links_C) const;
  void TraceRow(int v, const PixelRect& rect);
  void ShadeRow(int v, const PixelRect& rect, const Eigen::Isometry3d& X_CO, SimFrame* out);

  config::Rig rig_;
  Eigen::Isometry3d X_CW_;
  mesh::SolidTexture texture_;
  const sim::HandModel* hand_;
  config::SimCameraOptions options_;
  DepthNoiseModel noise_;
  double object_radius_m_;
  std::vector<Eigen::Vector3f> ray_dir_C_;  // unit ray per pixel
  // The wall: colour, true depth, and a few noisy versions to pick from per frame.
  std::vector<uint8_t> wall_rgb_;
  std::vector<float> wall_z_m_;
  std::vector<std::vector<uint16_t>> wall_depth_mm_;
  std::vector<float> cos_incidence_;  // scratch
  std::unique_ptr<Embree> embree_;
};

}  // namespace aurora::camera
