#include "services/fusion/core/mesh_extraction.h"

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "services/fusion/core/hole_filling.h"
#include "services/fusion/core/manifold_repair.h"

namespace aurora::fusion {

namespace {

mesh::TriangleMesh FromOpen3d(const open3d::geometry::TriangleMesh& m) {
  mesh::TriangleMesh out;
  out.vertices.reserve(m.vertices_.size());
  for (const Eigen::Vector3d& v : m.vertices_) out.vertices.push_back(v.cast<float>());
  out.triangles = m.triangles_;
  return out;
}

}  // namespace

MeshResult ExtractMesh(const std::vector<FusedPoint>& cloud,
                       const config::MeshingOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (static_cast<int>(cloud.size()) < std::max(50, options.normal_neighbours())) {
    throw std::invalid_argument("cannot mesh a cloud of " + std::to_string(cloud.size()) +
                                " points (at least 50 needed)");
  }
  open3d::geometry::PointCloud pc;
  pc.points_.reserve(cloud.size());
  for (const FusedPoint& p : cloud) pc.points_.push_back(p.p_O.cast<double>());
  pc.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(options.normal_neighbours()),
                     /*fast_normal_computation=*/true);
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (pc.normals_[i].dot(cloud[i].view_dir_O.cast<double>()) < 0) pc.normals_[i] *= -1.0;
  }
  auto [o3d_mesh, densities] = open3d::geometry::TriangleMesh::CreateFromPointCloudPoisson(
      pc, static_cast<size_t>(options.poisson_depth()), /*width=*/0, options.poisson_scale(),
      /*linear_fit=*/false, /*n_threads=*/1);
  if (options.trim_density_quantile() > 0 && !densities.empty()) {
    std::vector<double> sorted = densities;
    const size_t k = static_cast<size_t>(options.trim_density_quantile() * (sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
    std::vector<bool> remove(densities.size());
    for (size_t i = 0; i < densities.size(); ++i) remove[i] = densities[i] < sorted[k];
    o3d_mesh->RemoveVerticesByMask(remove);
  }
  // Clean-up: vertices the iso-surface puts twice at one place and the degenerate triangles
  // that leaves.
  o3d_mesh->RemoveDuplicatedVertices();
  o3d_mesh->RemoveDegenerateTriangles();
  o3d_mesh->RemoveDuplicatedTriangles();
  MeshResult result;
  result.mesh = FromOpen3d(*o3d_mesh);
  // Repair, removing as little as possible. Where the iso-surface lies on itself (a wall of
  // no thickness on a grid face: on the flat faces of the cube and the corner block, edges
  // of 4 triangles) the wall goes; where its sheets touch along an edge or at a vertex they
  // are cut apart, and where they cannot be, their triangles go. Then the largest component
  // is kept (small detached patches far from the data), and every hole (those cuts, cracks
  // where the octree's depth changes on a partial scan) is closed with a fan.
  mesh::RemoveBackToBackTriangles(&result.mesh);
  mesh::SplitNonManifold(&result.mesh);
  mesh::RemoveNonManifoldEdgeTriangles(&result.mesh);  // what could not be cut apart (rare)
  mesh::KeepLargestComponent(&result.mesh);
  mesh::FillHoles(&result.mesh);
  result.closed = mesh::IsClosed(result.mesh);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace aurora::fusion
