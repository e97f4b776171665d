#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

namespace aurora::mesh {

// A bad mesh file or mesh: unreadable, unknown format, empty, degenerate. The message names
// the file and what is wrong.
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An indexed triangle mesh in metres. Triangles are counter-clockwise seen from outside
// (outward normals by the right-hand rule).
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

struct MeshStats {
  Eigen::AlignedBox3f box;
  double area_m2 = 0;
  double volume_m3 = 0;       // signed: > 0 when the triangles face outwards
  int boundary_edges = 0;     // edges used by one triangle
  int nonmanifold_edges = 0;  // edges used by three or more
  bool closed = false;        // every edge shared by exactly two triangles
};

MeshStats ComputeStats(const TriangleMesh& mesh);

// Every edge shared by exactly two triangles.
bool IsClosed(const TriangleMesh& mesh);

}  // namespace aurora::mesh
