#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/mesh/triangle_mesh.h"

namespace aurora::mesh {

// `count` points uniformly distributed over the surface (area-weighted), deterministic in
// `seed`; with their triangle's outward unit normal when `normals` is not null.
std::vector<Eigen::Vector3f> SampleSurface(const TriangleMesh& mesh, int count, uint64_t seed,
                                           std::vector<Eigen::Vector3f>* normals = nullptr);

}  // namespace aurora::mesh
