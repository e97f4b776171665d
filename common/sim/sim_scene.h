#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>

#include "common/mesh/object_library.h"
#include "common/proto/sim_scene.pb.h"
#include "common/sim/hand_model.h"

namespace aurora::sim {

// The simulated scene as the sim camera and the sim hand both build it from one
// sim_scene.pbtxt: the object, the hand sized to it, the object's start pose, the seed.
struct SimScene {
  mesh::ObjectModel object;
  double object_radius_m = 0;  // bounding sphere about the object frame's origin
  Eigen::Isometry3d X_WO_initial = Eigen::Isometry3d::Identity();
  uint64_t seed = 0;
};

// `scene_path` names the file in messages and resolves a relative mesh path (a built-in
// object name is never taken for a path). @throws config::ConfigError
SimScene MakeSimScene(const config::SimSceneOptions& options, const std::string& scene_path);
SimScene LoadSimScene(const std::string& scene_path);

// Radius of the bounding sphere of `mesh` about the origin.
double BoundingRadius(const mesh::TriangleMesh& mesh);

// The splitmix64 finaliser of x + golden ratio: a well-mixed 64-bit value per input.
uint64_t SplitMix64(uint64_t x);

// A named, independent random stream of the scene's seed ("slip", "depth_noise", ...).
uint64_t DeriveSeed(uint64_t scene_seed, const std::string& stream);

}  // namespace aurora::sim
