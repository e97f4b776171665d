#include "eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/mesh/object_library.h"
#include "common/mesh/surface_sampling.h"

namespace aurora::eval {
namespace {

// A square of side L in the z = 0 plane, shifted by (dx, 0, dz).
mesh::TriangleMesh Square(double L, double dx = 0, double dz = 0) {
  mesh::TriangleMesh m;
  const float h = static_cast<float>(L / 2);
  for (auto [x, y] : {std::pair{-h, -h}, {h, -h}, {h, h}, {-h, h}}) {
    m.vertices.emplace_back(x + static_cast<float>(dx), y, static_cast<float>(dz));
  }
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(MetricsTest, AMeshAgainstItselfScoresOne) {
  const mesh::TriangleMesh cube = mesh::MakeObject("cube").mesh;
  for (const FScore& s : MeshFScores(cube, cube, 20000, 3)) {
    EXPECT_GE(s.f, 0.999) << "at " << s.tolerance_m;
  }
}

TEST(MetricsTest, AShiftedCopyScoresTheAnalyticValue) {
  // Shifted along the normal by 3.5 mm: every distance is 3.5 mm (plus the sample spacing).
  const auto normal = MeshFScores(Square(0.2, 0, 0.0035), Square(0.2), 40000, 1);
  EXPECT_LT(normal[0].f, 0.01);  // F@2
  EXPECT_GT(normal[1].f, 0.99);  // F@5
  EXPECT_GT(normal[2].f, 0.99);  // F@10
  // Shifted in the plane by s = 5 cm: at tau = 5 mm, precision = recall = (L - s + tau) / L.
  const auto in_plane = MeshFScores(Square(0.2, 0.05), Square(0.2), 40000, 2);
  const double expected = (0.2 - 0.05 + 0.005) / 0.2;
  EXPECT_NEAR(in_plane[1].precision, expected, 0.01);
  EXPECT_NEAR(in_plane[1].recall, expected, 0.01);
  EXPECT_NEAR(in_plane[1].f, expected, 0.01);
}

TEST(MetricsTest, APartialCloudIsPreciseButRecallsLittle) {
  const mesh::TriangleMesh cube = mesh::MakeObject("cube").mesh;
  std::vector<Eigen::Vector3f> half;
  for (const Eigen::Vector3f& p : mesh::SampleSurface(cube, 20000, 5)) {
    if (p.z() > 0.0249) half.push_back(p);  // the top face only: 1/6 of the surface
  }
  const auto s = PointCloudFScores(half, cube, 20000, 6);
  EXPECT_GT(s[1].precision, 0.999);
  EXPECT_NEAR(s[1].recall, 1.0 / 6 + 4 * 0.05 * 0.005 / 0.015, 0.02);  // the top + a 5 mm band
  EXPECT_LT(s[1].f, 0.5);
}

TEST(MetricsTest, EmptyReconstructionScoresZero) {
  const mesh::TriangleMesh cube = mesh::MakeObject("cube").mesh;
  const auto s = PointCloudFScores({}, cube, 1000, 1);
  for (const FScore& f : s) EXPECT_EQ(f.f, 0.0);
}

TEST(MetricsTest, FAucIsTheMeanOfTheSamples) {
  EXPECT_DOUBLE_EQ(FAuc({0.2, 0.4, 0.6}), 0.4);
  EXPECT_DOUBLE_EQ(FAuc({}), 0.0);
}

}  // namespace
}  // namespace aurora::eval
