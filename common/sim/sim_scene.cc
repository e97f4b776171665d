#include "common/sim/sim_scene.h"

#include <algorithm>

#include "common/config/config_loader.h"

namespace aurora::sim {

double BoundingRadius(const mesh::TriangleMesh& mesh) {
  double r = 0;
  for (const Eigen::Vector3f& v : mesh.vertices) r = std::max(r, static_cast<double>(v.norm()));
  return r;
}

SimScene MakeSimScene(const config::SimSceneOptions& options, const std::string& scene_path) {
  const std::vector<std::string> known = mesh::KnownObjectNames();
  const bool built_in = std::find(known.begin(), known.end(), options.object()) != known.end();
  const std::string name_or_path =
      built_in ? options.object() : config::ResolveConfigPath(scene_path, options.object());
  SimScene scene;
  try {
    scene.object = mesh::MakeObject(name_or_path, options.object_size_m());
  } catch (const mesh::MeshError& e) {
    throw config::ConfigError(scene_path + ": field 'object': " + e.what());
  }
  scene.object_radius_m = BoundingRadius(scene.object.mesh);
  if (options.has_q_wo_initial()) {
    const config::Quaternion& q = options.q_wo_initial();
    scene.X_WO_initial.linear() =
        Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  }
  scene.X_WO_initial.translation() = HandModel(scene.object_radius_m).ObjectCenter_W();
  scene.seed = options.seed();
  return scene;
}

SimScene LoadSimScene(const std::string& scene_path) {
  return MakeSimScene(config::LoadConfig<config::SimSceneOptions>(scene_path), scene_path);
}

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

uint64_t DeriveSeed(uint64_t scene_seed, const std::string& stream) {
  uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a of the stream's name
  for (unsigned char c : stream) h = (h ^ c) * 0x100000001b3ULL;
  return SplitMix64(scene_seed ^ SplitMix64(h));
}

}  // namespace aurora::sim
