#include "services/fusion/core/manifold_repair.h"

#include <gtest/gtest.h>

#include "common/mesh/triangle_mesh.h"
#include "services/fusion/core/hole_filling.h"

namespace aurora::mesh {
namespace {

// An axis-aligned box [x0, x0 + 1] x [0, 1] x [0, 1] with outward triangles, its vertices
// appended to `mesh`. Vertex i of the box is at bit 0 -> x, bit 1 -> y, bit 2 -> z.
void AppendBox(float x0, TriangleMesh* mesh) {
  const int base = static_cast<int>(mesh->vertices.size());
  for (int i = 0; i < 8; ++i) {
    mesh->vertices.emplace_back(x0 + ((i & 1) ? 1.f : 0.f), (i & 2) ? 1.f : 0.f,
                                (i & 4) ? 1.f : 0.f);
  }
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    mesh->triangles.emplace_back(base + q[0], base + q[1], base + q[2]);
    mesh->triangles.emplace_back(base + q[0], base + q[2], base + q[3]);
  }
}

// The defect Poisson left on the cube and the corner block: two boxes side by side that share
// the vertices of the face between them, each keeping its own triangles there. The shared
// face is a wall of no thickness, both sides surface, and its edges have 4 triangles.
TriangleMesh TwoBoxesWithAWallBetween(bool other_diagonal) {
  TriangleMesh mesh;
  AppendBox(0.f, &mesh);
  AppendBox(1.f, &mesh);
  // Weld the second box's -x face (its vertices 0, 2, 4, 6) onto the first's +x face.
  const int weld[8] = {1, -1, 3, -1, 5, -1, 7, -1};
  for (Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] >= 8 && weld[t[k] - 8] >= 0) t[k] = weld[t[k] - 8];
    }
  }
  if (other_diagonal) {
    // The second box's side of the wall (its first two triangles), cut along the other
    // diagonal of the quad 1 5 7 3.
    mesh.triangles[12] = Eigen::Vector3i(1, 5, 7);
    mesh.triangles[13] = Eigen::Vector3i(1, 7, 3);
  }
  return mesh;
}

TEST(ManifoldRepairTest, AWallOfNoThicknessMakesTheMeshOpenAndIsRemoved) {
  TriangleMesh mesh = TwoBoxesWithAWallBetween(false);
  const MeshStats before = ComputeStats(mesh);
  ASSERT_FALSE(before.closed);
  EXPECT_EQ(before.boundary_edges, 0);
  EXPECT_EQ(before.nonmanifold_edges, 4 + 1);  // the wall's sides and its diagonal
  EXPECT_EQ(RemoveBackToBackTriangles(&mesh), 4);
  const MeshStats after = ComputeStats(mesh);
  EXPECT_TRUE(after.closed);
  EXPECT_NEAR(after.volume_m3, 2.0, 1e-6);  // one 2 x 1 x 1 box, facing outwards
  EXPECT_NEAR(after.area_m2, 10.0, 1e-6);
}

TEST(ManifoldRepairTest, AWallCutAlongDifferentDiagonalsOnItsTwoSidesIsRemoved) {
  TriangleMesh mesh = TwoBoxesWithAWallBetween(true);
  ASSERT_FALSE(IsClosed(mesh));
  EXPECT_EQ(RemoveBackToBackTriangles(&mesh), 4);
  const MeshStats after = ComputeStats(mesh);
  EXPECT_TRUE(after.closed);
  EXPECT_NEAR(after.volume_m3, 2.0, 1e-6);
}

// Two unit boxes, the second at (1, 1, 0): it shares the first box's edge x = 1, y = 1
// (vertices 3 and 7), which then has 4 triangles.
TriangleMesh BoxesSharingAnEdge() {
  TriangleMesh mesh;
  AppendBox(0.f, &mesh);
  AppendBox(1.f, &mesh);
  for (int i = 8; i < 16; ++i) mesh.vertices[i].y() += 1.f;
  for (Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] == 8) t[k] = 3;   // (1, 1, 0)
      if (t[k] == 12) t[k] = 7;  // (1, 1, 1)
    }
  }
  return mesh;
}

TEST(ManifoldRepairTest, TwoBoxesTouchingAlongAnEdgeAreCutApart) {
  TriangleMesh mesh = BoxesSharingAnEdge();
  const MeshStats before = ComputeStats(mesh);
  ASSERT_FALSE(before.closed);
  EXPECT_EQ(before.nonmanifold_edges, 1);
  EXPECT_EQ(RemoveBackToBackTriangles(&mesh), 0);  // no wall here
  const ManifoldRepairStats stats = SplitNonManifold(&mesh);
  EXPECT_EQ(stats.edges_split, 1);
  EXPECT_EQ(stats.edges_unpaired, 0);
  EXPECT_EQ(stats.vertices_added, 2);  // the edge's two ends, once per box
  const MeshStats after = ComputeStats(mesh);
  EXPECT_TRUE(after.closed);
  EXPECT_NEAR(after.volume_m3, 2.0, 1e-6);
  // Cut apart: two components of 12 triangles; the largest is the first.
  EXPECT_EQ(KeepLargestComponent(&mesh), 12);
  EXPECT_EQ(mesh.vertices.size(), 8u);
  EXPECT_TRUE(IsClosed(mesh));
  EXPECT_NEAR(ComputeStats(mesh).volume_m3, 1.0, 1e-6);
}

TEST(ManifoldRepairTest, TrianglesOnAnEdgeOfMoreThanTwoCanBeCutOutAndTheHolesClosed) {
  TriangleMesh mesh = BoxesSharingAnEdge();
  ASSERT_EQ(ComputeStats(mesh).nonmanifold_edges, 1);
  EXPECT_EQ(RemoveNonManifoldEdgeTriangles(&mesh), 4);
  EXPECT_EQ(ComputeStats(mesh).nonmanifold_edges, 0);
  EXPECT_EQ(FillHoles(&mesh), 2);  // one hole per box, both through the edge's ends
  EXPECT_TRUE(IsClosed(mesh));
}

TEST(ManifoldRepairTest, AManifoldMeshIsLeftAlone) {
  TriangleMesh mesh;
  AppendBox(0.f, &mesh);
  const TriangleMesh copy = mesh;
  EXPECT_EQ(RemoveBackToBackTriangles(&mesh), 0);
  const ManifoldRepairStats stats = SplitNonManifold(&mesh);
  EXPECT_EQ(stats.edges_split + stats.edges_unpaired + stats.vertices_added, 0);
  EXPECT_EQ(RemoveNonManifoldEdgeTriangles(&mesh), 0);
  EXPECT_EQ(KeepLargestComponent(&mesh), 0);
  EXPECT_EQ(mesh.vertices, copy.vertices);
  EXPECT_EQ(mesh.triangles, copy.triangles);
}

TEST(ManifoldRepairTest, HolesTouchingAtAVertexAreClosedAsSimpleLoops) {
  // What the old repair did with the wall: cut triangles away until each edge had two. Here
  // two boxes share only the vertex (1, 1, 1) and each misses the triangle at that corner
  // on one face: one boundary through that vertex twice. A fan over it as one loop gave the
  // spoke to that vertex four triangles.
  TriangleMesh mesh;
  AppendBox(0.f, &mesh);
  AppendBox(1.f, &mesh);
  for (int i = 8; i < 16; ++i) mesh.vertices[i] += Eigen::Vector3f(0.f, 1.f, 1.f);
  for (Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] == 8) t[k] = 7;  // the second box's (0, 0, 0) is the first's (1, 1, 1)
    }
  }
  ASSERT_TRUE(IsClosed(mesh));
  // The first box's +x face triangle at vertex 7 ({1, 3, 7}) and the second's -y face
  // triangle at its vertex 0 ({8, 9, 13} welded to {7, 9, 13}).
  mesh.triangles.erase(mesh.triangles.begin() + 12 + 4);
  mesh.triangles.erase(mesh.triangles.begin() + 2);
  ASSERT_EQ(ComputeStats(mesh).boundary_edges, 6);
  EXPECT_EQ(FillHoles(&mesh), 2);
  const MeshStats after = ComputeStats(mesh);
  EXPECT_TRUE(after.closed);
  EXPECT_EQ(after.nonmanifold_edges, 0);
}

}  // namespace
}  // namespace aurora::mesh
