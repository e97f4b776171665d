#pragma once

#include <vector>

#include "common/mesh/triangle_mesh.h"
#include "services/fusion/core/fusion.h"
#include "services/fusion/proto/fusion_options.pb.h"

namespace aurora::fusion {

struct MeshResult {
  mesh::TriangleMesh mesh;
  bool closed = false;  // every edge shared by exactly two triangles
  double seconds = 0;
};

// The final mesh from the fused cloud: normals by PCA over the k nearest neighbours,
// oriented by each point's viewing direction (the side the camera saw), then screened
// Poisson reconstruction (Open3D's, Kazhdan & Hoppe 2013), single-threaded. With
// trim_density_quantile > 0, the vertices whose Poisson density is in that lowest quantile
// (far from any sample) are removed — which opens the surface where nothing was seen, so the
// default keeps the mesh closed. @throws std::invalid_argument for a cloud too small to mesh.
MeshResult ExtractMesh(const std::vector<FusedPoint>& cloud, const config::MeshingOptions& options);

}  // namespace aurora::fusion
