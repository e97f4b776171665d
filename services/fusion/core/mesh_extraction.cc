#include "services/fusion/core/mesh_extraction.h"

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "common/mesh/marching_tetrahedra.h"
#include "services/fusion/core/free_space_volume.h"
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

// Drops the connected components (by shared vertices) with fewer than `share` of the largest
// one's triangles: specks where a few noisy depth samples fell in free space. Each component
// of the level set is closed, so what stays is closed too.
void DropSpecks(double share, mesh::TriangleMesh* m) {
  std::vector<int> parent(m->vertices.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Eigen::Vector3i& t : m->triangles) {
    parent[find(t[0])] = find(t[1]);
    parent[find(t[1])] = find(t[2]);
  }
  std::vector<int> count(m->vertices.size(), 0);
  for (const Eigen::Vector3i& t : m->triangles) ++count[find(t[0])];
  int largest = 0;
  for (const int c : count) largest = std::max(largest, c);
  std::vector<int> remap(m->vertices.size(), -1);
  mesh::TriangleMesh out;
  for (const Eigen::Vector3i& t : m->triangles) {
    if (count[find(t[0])] < share * largest) continue;
    Eigen::Vector3i n;
    for (int c = 0; c < 3; ++c) {
      if (remap[t[c]] < 0) {
        remap[t[c]] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(m->vertices[t[c]]);
      }
      n[c] = remap[t[c]];
    }
    out.triangles.push_back(n);
  }
  *m = std::move(out);
}

// Taubin's lambda|mu smoothing (Taubin 1995): each pair of steps moves every vertex by
// lambda, then by mu < -lambda, towards the mean of its neighbours, a low-pass filter that does
// not shrink the mesh as plain Laplacian steps do. The triangles stay as they are.
void TaubinSmooth(int iterations, mesh::TriangleMesh* m) {
  std::vector<std::vector<int>> neighbours(m->vertices.size());
  for (const Eigen::Vector3i& t : m->triangles) {
    for (int c = 0; c < 3; ++c) {
      neighbours[t[c]].push_back(t[(c + 1) % 3]);
      neighbours[t[c]].push_back(t[(c + 2) % 3]);
    }
  }
  for (std::vector<int>& n : neighbours) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  std::vector<Eigen::Vector3f> moved(m->vertices.size());
  constexpr float kLambda = 0.5f, kMu = -0.53f;
  for (int it = 0; it < 2 * iterations; ++it) {
    const float w = it % 2 == 0 ? kLambda : kMu;
    for (size_t v = 0; v < m->vertices.size(); ++v) {
      moved[v] = m->vertices[v];
      if (neighbours[v].empty()) continue;
      Eigen::Vector3f mean = Eigen::Vector3f::Zero();
      for (const int u : neighbours[v]) mean += m->vertices[u];
      mean /= static_cast<float>(neighbours[v].size());
      moved[v] += w * (mean - m->vertices[v]);
    }
    m->vertices.swap(moved);
  }
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void CheckHasSurface(const std::vector<FusedPoint>& cloud) {
  if (cloud.empty()) throw std::invalid_argument("no surface to mesh: the cloud is empty");
  if (cloud.size() < 3) {
    throw std::invalid_argument("no surface to mesh: the cloud has " +
                                std::to_string(cloud.size()) + " point(s)");
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const FusedPoint& p : cloud) mean += p.p_O.cast<double>();
  mean /= static_cast<double>(cloud.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const FusedPoint& p : cloud) {
    const Eigen::Vector3d d = p.p_O.cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(cloud.size());
  const Eigen::Vector3d eigen = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();
  // The middle spread below 0.1 mm: the points lie on a line (or on one point).
  if (!(eigen[1] > 1e-8)) {
    throw std::invalid_argument("no surface to mesh: the cloud's " + std::to_string(cloud.size()) +
                                " points are collinear (spread " +
                                std::to_string(1e3 * std::sqrt(std::max(0.0, eigen[1]))) +
                                " mm across their line)");
  }
}

MeshResult ExtractMesh(const std::vector<FusedPoint>& cloud,
                       const std::vector<DepthKeyframe>& keyframes,
                       const config::MeshingOptions& options, double voxel_size_m) {
  if (options.method() == config::MeshingOptions::POISSON)
    return ExtractPoissonMesh(cloud, options);
  try {
    return ExtractVolumeMesh(cloud, keyframes, options.volume(),
                             voxel_size_m > 0 ? voxel_size_m : options.volume().voxel_size_m());
  } catch (const EmptyVolumeError& e) {
    if (!options.poisson_fallback()) throw;
    // The keyframes disagree about what is empty, but the cloud is what they measured: a
    // mesh of it (open to flaps, see POISSON) is more use than none, and it says so.
    MeshResult result = ExtractPoissonMesh(cloud, options);
    result.fallback = std::string("Poisson on the cloud: ") + e.what();
    return result;
  }
}

MeshResult ExtractVolumeMesh(const std::vector<FusedPoint>& cloud,
                             const std::vector<DepthKeyframe>& keyframes,
                             const config::VolumeOptions& options, double voxel_size_m) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckHasSurface(cloud);
  if (keyframes.empty()) {
    throw std::invalid_argument("no keyframes: the free-space volume has no evidence to mesh");
  }
  const mesh::ScalarGrid grid = FuseVolume(keyframes, ObservedBox(cloud), voxel_size_m, options,
                                           /*stats=*/nullptr, &cloud);
  MeshResult result;
  result.mesh = mesh::ExtractIsoSurface(grid);
  if (result.mesh.triangles.empty()) {
    throw EmptyVolumeError("no surface to mesh: the volume of " + std::to_string(keyframes.size()) +
                           " keyframes holds nothing inside (no depth on the cloud's box)");
  }
  DropSpecks(0.01, &result.mesh);
  if (options.taubin_iterations() > 0) TaubinSmooth(options.taubin_iterations(), &result.mesh);
  result.closed = mesh::IsClosed(result.mesh);
  result.seconds = Seconds(t0);
  return result;
}

MeshResult ExtractPoissonMesh(const std::vector<FusedPoint>& cloud,
                              const config::MeshingOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckHasSurface(cloud);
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
  result.seconds = Seconds(t0);
  return result;
}

}  // namespace aurora::fusion
