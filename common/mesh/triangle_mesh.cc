#include "common/mesh/triangle_mesh.h"

#include <algorithm>
#include <cstdint>

namespace aurora::mesh {
namespace {

// An undirected edge as one sortable key: the smaller vertex index in the high half.
uint64_t EdgeKey(int a, int b) {
  const auto lo = static_cast<uint32_t>(std::min(a, b));
  const auto hi = static_cast<uint32_t>(std::max(a, b));
  return (static_cast<uint64_t>(lo) << 32) | hi;
}

}  // namespace

MeshStats ComputeStats(const TriangleMesh& mesh) {
  MeshStats stats;
  for (const Eigen::Vector3f& v : mesh.vertices) stats.box.extend(v);

  // Area and signed volume in double: a float sum over ~10^5 triangles loses digits.
  double area = 0;
  double volume6 = 0;  // 6 × the signed volume: sum of det(a, b, c) (divergence theorem)
  std::vector<uint64_t> edges;
  edges.reserve(3 * mesh.triangles.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    area += 0.5 * (b - a).cross(c - a).norm();
    volume6 += a.dot(b.cross(c));
    edges.push_back(EdgeKey(t[0], t[1]));
    edges.push_back(EdgeKey(t[1], t[2]));
    edges.push_back(EdgeKey(t[2], t[0]));
  }
  stats.area_m2 = area;
  stats.volume_m3 = volume6 / 6.0;

  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    const size_t uses = j - i;
    if (uses == 1) ++stats.boundary_edges;
    if (uses >= 3) ++stats.nonmanifold_edges;
    i = j;
  }
  stats.closed =
      !mesh.triangles.empty() && stats.boundary_edges == 0 && stats.nonmanifold_edges == 0;
  return stats;
}

bool IsClosed(const TriangleMesh& mesh) { return ComputeStats(mesh).closed; }

}  // namespace aurora::mesh
