#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "aurora/mesh_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "common/mesh/triangle_mesh.h"
#include "common/wire/wire_only.h"

namespace aurora::wire {

// The fused cloud and the mesh on the wire (point_cloud_t, mesh_t) as core types: the one
// place the planner, fusion and eval turn their `float x[n][3]` rows into Eigen vectors.

// The cloud's points p_m, in its frame (point_cloud_t.frame).
std::vector<Eigen::Vector3f> PointsFromLcm(const aurora::point_cloud_t& cloud);
// The cloud's view directions as sent (unit, towards the camera; num_view_dirs of them, 0
// where the sender has none).
std::vector<Eigen::Vector3f> ViewDirsFromLcm(const aurora::point_cloud_t& cloud);

// A mesh's vertices and triangles (and back: `utime`, the counts; the other fields are the
// sender's to fill).
mesh::TriangleMesh FromLcm(const aurora::mesh_t& msg);
aurora::mesh_t ToLcm(const mesh::TriangleMesh& mesh, int64_t utime);

}  // namespace aurora::wire
