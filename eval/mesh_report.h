#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/mesh/mesh_checks.h"
#include "eval/episode_record.h"
#include "eval/metrics.h"
#include "services/fusion/proto/fusion_options.pb.h"

namespace aurora::eval {

// The report's view of a mesh (issue 11): the checks of common/mesh/mesh_checks.h and how far
// it strays from what was observed.
struct MeshQuality {
  mesh::MeshChecks checks;
  // The largest distance of a mesh vertex from the nearest fused point: a flap, or a surface
  // closing what nobody saw. NaN without a mesh or a cloud.
  double max_distance_from_cloud_m = std::numeric_limits<double>::quiet_NaN();
  // The share of the mesh's area (by triangle centroid) farther than 5 mm from the cloud.
  double area_beyond_5mm = std::numeric_limits<double>::quiet_NaN();
};

// Whether the mesh has triangles of non-zero total area (something to sample and score).
bool HasSurfaceArea(const mesh::TriangleMesh& mesh);

MeshQuality AssessMesh(const mesh::TriangleMesh& mesh, const std::vector<Eigen::Vector3f>& cloud);

// Everything the report says about meshes.
struct MeshEvaluation {
  bool has_mesh = false;
  std::string no_mesh_reason;  // why there is none (a cloud with no surface, no STOP, ...)
  std::string fallback;        // why fusion's mesh came from its fallback, or ""
  MeshQuality final_mesh;
  // The timeline: a coarse volume mesh (timeline_voxel_size_m) of the keyframes up to each
  // whole second, made here from the recorded keyframes and clouds (a function of recorded
  // messages only, so a live run, its log and a replay score the same). NaN where no mesh
  // could be made (no surface yet).
  std::vector<double> f5_mesh_at_second;
  std::vector<double> timeline_mesh_ms;  // per timeline mesh
  // Screened Poisson on the final cloud in the same run, for comparison (when asked for).
  bool has_poisson = false;
  std::vector<FScore> poisson_fscore;
  MeshQuality poisson;
  double poisson_ms = 0;
};

// @param compare_poisson also meshes the final cloud with method POISSON (~1-2 s).
// @param X_OtrueO the first-frame alignment (eval/tracking_metrics.h): meshes are made in the
// tracker's O and scored in the truth's frame.
MeshEvaluation EvaluateMeshes(const EpisodeRecord& r, const config::MeshingOptions& options,
                              bool compare_poisson,
                              const Eigen::Isometry3d& X_OtrueO = Eigen::Isometry3d::Identity());

// `mesh` with its vertices moved by X.
mesh::TriangleMesh MovedMesh(const Eigen::Isometry3d& X, mesh::TriangleMesh mesh);

// report.json's `mesh_checks` object (no wall-clock figures: it is part of the data path that
// a replay and the two run modes reproduce).
nlohmann::ordered_json MeshChecksJson(const EpisodeRecord& r, const MeshEvaluation& e);
// The timeline meshes' wall-clock times, for report.json's `timings_ms`.
nlohmann::ordered_json MeshTimingsJson(const MeshEvaluation& e);

// The final mesh coloured from the fused cloud: each vertex takes the colour of its nearest
// fused point (grey when the cloud has no colour). Empty for a mesh without vertices.
std::vector<Eigen::Matrix<uint8_t, 3, 1>> VertexColors(const mesh::TriangleMesh& mesh,
                                                       const aurora::point_cloud_t& cloud);

// A binary PLY with per-vertex RGB (and triangles when the mesh has them).
// @throws std::runtime_error naming a file that cannot be written.
void SaveColoredPly(const std::string& path, const mesh::TriangleMesh& mesh,
                    const std::vector<Eigen::Matrix<uint8_t, 3, 1>>& colors);

}  // namespace aurora::eval
