#include "common/wire/cloud_wire.h"

#include <gtest/gtest.h>

#include <vector>

#include "common/bus/bus.h"
#include "common/testing/service_fixture.h"

namespace aurora::wire {
namespace {

TEST(CloudWireTest, PointsAndViewDirectionsComeBackAsSentRowByRow) {
  aurora::point_cloud_t c{};
  c.num_points = 2;
  c.p_m = {{0.1f, -0.2f, 0.3f}, {4.0f, 5.0f, -6.0f}};
  c.num_view_dirs = 1;
  c.view_dir = {{0.0f, 0.6f, 0.8f}};
  const std::vector<Eigen::Vector3f> p = PointsFromLcm(c);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0], Eigen::Vector3f(0.1f, -0.2f, 0.3f));
  EXPECT_EQ(p[1], Eigen::Vector3f(4.0f, 5.0f, -6.0f));
  const std::vector<Eigen::Vector3f> v = ViewDirsFromLcm(c);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0], Eigen::Vector3f(0.0f, 0.6f, 0.8f));
  EXPECT_TRUE(ViewDirsFromLcm(aurora::point_cloud_t{}).empty());
}

TEST(CloudWireTest, AMeshSurvivesTheWireAndItsEncoding) {
  mesh::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {0.01f, 0, 0}, {0, 0.02f, 0}, {0, 0, -0.03f}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  const aurora::mesh_t msg = ToLcm(m, 1234);
  EXPECT_EQ(msg.utime, 1234);
  EXPECT_EQ(msg.num_vertices, 4);
  EXPECT_EQ(msg.num_triangles, 4);
  const std::vector<uint8_t> bytes = testing::Encode(msg);
  aurora::mesh_t decoded;
  ASSERT_EQ(bus::DecodeMessage(bytes.data(), static_cast<int>(bytes.size()), &decoded), "");
  const mesh::TriangleMesh back = FromLcm(decoded);
  EXPECT_EQ(back.vertices, m.vertices);
  EXPECT_EQ(back.triangles, m.triangles);
}

}  // namespace
}  // namespace aurora::wire
