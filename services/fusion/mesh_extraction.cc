#include "services/fusion/mesh_extraction.h"

#include "common/mesh/hole_filling.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>

namespace aurora::fusion {

namespace {

mesh::TriangleMesh FromOpen3d(const open3d::geometry::TriangleMesh& m) {
  mesh::TriangleMesh out;
  out.vertices.reserve(m.vertices_.size());
  for (const Eigen::Vector3d& v : m.vertices_) out.vertices.push_back(v.cast<float>());
  out.triangles = m.triangles_;
  return out;
}

void ToOpen3d(const mesh::TriangleMesh& m, open3d::geometry::TriangleMesh* out) {
  out->Clear();
  for (const Eigen::Vector3f& v : m.vertices) out->vertices_.push_back(v.cast<double>());
  out->triangles_ = m.triangles;
}

}  // namespace

MeshResult ExtractMesh(const std::vector<FusedPoint>& cloud, const config::MeshingOptions& options) {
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
  // Clean-up: vertices the iso-surface puts twice at one place, the degenerate triangles that
  // leaves, and small detached patches far from the data (keep the largest component).
  o3d_mesh->RemoveDuplicatedVertices();
  o3d_mesh->RemoveDegenerateTriangles();
  o3d_mesh->RemoveDuplicatedTriangles();
  {
    auto [cluster_of_triangle, cluster_sizes, cluster_areas] = o3d_mesh->ClusterConnectedTriangles();
    if (cluster_sizes.size() > 1) {
      const int largest = static_cast<int>(std::max_element(cluster_sizes.begin(), cluster_sizes.end()) -
                                           cluster_sizes.begin());
      std::vector<bool> remove(cluster_of_triangle.size());
      for (size_t i = 0; i < remove.size(); ++i) remove[i] = cluster_of_triangle[i] != largest;
      o3d_mesh->RemoveTrianglesByMask(remove);
      o3d_mesh->RemoveUnreferencedVertices();
    }
  }
  // Open3D's Poisson leaves cracks where the octree's depth changes on a partial scan: cut
  // non-manifold edges free (Open3D removes their smallest triangles) and close every
  // boundary loop with a fan; twice, as closing can expose a few more.
  MeshResult result;
  for (int pass = 0; pass < 3; ++pass) {
    o3d_mesh->RemoveNonManifoldEdges();
    o3d_mesh->OrientTriangles();  // consistent winding, so every boundary loop can be followed
    result.mesh = FromOpen3d(*o3d_mesh);
    mesh::FillHoles(&result.mesh);
    result.closed = mesh::IsClosed(result.mesh);
    if (result.closed) break;
    ToOpen3d(result.mesh, o3d_mesh.get());
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace aurora::fusion
