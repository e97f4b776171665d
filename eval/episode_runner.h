#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "aurora/mesh_t.hpp"
#include "aurora/plan_record_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "common/mesh/object_library.h"

namespace aurora::eval {

struct EpisodeSpec {
  std::string object = "cube";   // a built-in name or a mesh file
  double object_size_m = 0;      // 0: the object's own size
  std::string planner = "fixed";
  uint64_t seed = 1;
  double budget_s = 30;
  std::string config_dir;        // the shipped configs (lockstep pair, tracker, fusion, planner)
  std::string work_dir;          // where the episode's scene file is written
};

struct EpisodeRecord {
  bool finished = false;          // the mesh came out before the wall-clock limit
  double wall_s = 0;
  mesh::ObjectModel truth;
  aurora::point_cloud_t cloud;    // the final fused cloud
  aurora::mesh_t mesh;            // the final mesh
  std::vector<aurora::plan_record_t> plans;
  std::vector<double> plan_t_s;   // rig time of each plan record since the start
  // The fused cloud at each whole second of rig time (the timeline).
  std::vector<std::vector<Eigen::Vector3f>> cloud_at_second;
  int64_t frames_published = 0, frames_tracked = 0, keyframes = 0, frames_missing = 0;
  double tracker_ms_median = 0, fusion_ms_last = 0;
};

// One closed-loop episode with every service on one memq:// bus and one thread, in lockstep
// (the hand is the clock), true poses. Deterministic for a spec. @throws config::ConfigError
// for a bad object or config.
EpisodeRecord RunInProcess(const EpisodeSpec& spec, double wall_limit_s = 300);

std::vector<Eigen::Vector3f> Points(const aurora::point_cloud_t& cloud);
mesh::TriangleMesh Mesh(const aurora::mesh_t& mesh);

}  // namespace aurora::eval
