// The report's mesh part: an episode without a surface (empty cloud, one point, collinear
// points, no mesh) is scored and written up with a message, never an abort; a mesh's checks
// and colours reach report.json and mesh.ply.
#include "eval/mesh_report.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "common/mesh/object_library.h"
#include "common/wire/cloud_wire.h"
#include "eval/report.h"

namespace aurora::eval {
namespace {

EpisodeRecord RecordWithCloud(const std::vector<Eigen::Vector3f>& points) {
  EpisodeRecord r;
  r.truth = mesh::MakeObject("cube");
  r.start_utime = 0;
  r.budget_s = 2;
  r.cloud.num_points = static_cast<int32_t>(points.size());
  for (const Eigen::Vector3f& p : points) r.cloud.p_m.push_back({p.x(), p.y(), p.z()});
  r.cloud_at_second.assign(3, points);
  return r;
}

std::string TempDir() {
  char tmpl[] = "/tmp/aurora_mesh_report_XXXXXX";
  return mkdtemp(tmpl);
}

TEST(MeshReportTest, ACloudWithNoSurfaceIsReportedNotAborted) {
  const std::vector<std::vector<Eigen::Vector3f>> clouds = {
      {}, {Eigen::Vector3f(0, 0, 0)}, {{0, 0, 0}, {0.001f, 0, 0}, {0.002f, 0, 0}, {0.003f, 0, 0}}};
  const char* reasons[] = {"the cloud is empty", "1 point", "collinear"};
  for (size_t i = 0; i < clouds.size(); ++i) {
    const EpisodeRecord r = RecordWithCloud(clouds[i]);
    EpisodeScores s;
    ASSERT_NO_THROW(s = Score(r));
    EXPECT_EQ(s.mesh[1].f, 0.0);
    const auto j = ReportJson(ReportInfo{}, r, s);
    EXPECT_FALSE(j["mesh_checks"]["has_mesh"].get<bool>());
    EXPECT_NE(j["mesh_checks"]["no_mesh_reason"].get<std::string>().find(reasons[i]),
              std::string::npos)
        << j["mesh_checks"].dump();
    ASSERT_EQ(j["timeline"].size(), 3u);
    EXPECT_TRUE(j["timeline"][0]["f5_mesh"].is_null());  // no timeline mesh either
    const std::string dir = TempDir();
    ASSERT_NO_THROW(WriteReport(dir, ReportInfo{}, r, s));
    std::ifstream md(dir + "/report.md");
    std::stringstream text;
    text << md.rdbuf();
    EXPECT_NE(text.str().find("No mesh"), std::string::npos);
  }
}

// A mesh whose triangles all have zero area (once: SampleSurface's MeshError "the mesh has no
// surface area" aborted the report): scored F = 0 and reported with the reason.
TEST(MeshReportTest, AMeshWithNoSurfaceAreaIsReportedNotAborted) {
  EpisodeRecord r = RecordWithCloud({{0, 0, 0}, {0.01f, 0, 0}, {0, 0.01f, 0}, {0, 0, 0.01f}});
  r.finished = true;
  r.mesh.num_vertices = 3;
  r.mesh.vertex_m = {{0, 0, 0}, {0.01f, 0, 0}, {0.02f, 0, 0}};  // collinear
  r.mesh.num_triangles = 1;
  r.mesh.triangle = {{0, 1, 2}};
  EpisodeScores s;
  ASSERT_NO_THROW(s = Score(r));
  EXPECT_EQ(s.mesh[1].f, 0.0);
  const auto j = ReportJson(ReportInfo{}, r, s);
  EXPECT_FALSE(j["mesh_checks"]["has_mesh"].get<bool>());
  EXPECT_NE(j["mesh_checks"]["no_mesh_reason"].get<std::string>().find("no surface area"),
            std::string::npos)
      << j["mesh_checks"].dump();
  ASSERT_NO_THROW(WriteReport(TempDir(), ReportInfo{}, r, s));
}

TEST(MeshReportTest, AClosedMeshIsCheckedAndColouredFromTheCloud) {
  const mesh::TriangleMesh cube = mesh::MakeObject("cube").mesh;
  EpisodeRecord r = RecordWithCloud(cube.vertices);
  r.cloud.num_colors = r.cloud.num_points;
  r.cloud.rgb.assign(r.cloud.num_points, {200, 10, 30});
  r.mesh.num_vertices = static_cast<int32_t>(cube.vertices.size());
  for (const Eigen::Vector3f& v : cube.vertices) r.mesh.vertex_m.push_back({v.x(), v.y(), v.z()});
  r.mesh.num_triangles = static_cast<int32_t>(cube.triangles.size());
  for (const Eigen::Vector3i& t : cube.triangles) r.mesh.triangle.push_back({t[0], t[1], t[2]});
  r.finished = true;
  const EpisodeScores s = Score(r);
  const auto j = ReportJson(ReportInfo{}, r, s);
  const auto& f = j["mesh_checks"]["final"];
  EXPECT_TRUE(j["mesh_checks"]["has_mesh"].get<bool>());
  EXPECT_TRUE(f["closed"].get<bool>());
  EXPECT_TRUE(f["manifold"].get<bool>());
  EXPECT_EQ(f["self_intersections"].get<int>(), 0);
  EXPECT_NEAR(f["max_distance_from_cloud_mm"].get<double>(), 0.0, 1e-6);  // its own vertices
  const auto colors = VertexColors(wire::FromLcm(r.mesh), r.cloud);
  ASSERT_EQ(colors.size(), cube.vertices.size());
  EXPECT_EQ(colors[0], (Eigen::Matrix<uint8_t, 3, 1>(200, 10, 30)));
  const std::string dir = TempDir();
  SaveColoredPly(dir + "/m.ply", wire::FromLcm(r.mesh), colors);
  const mesh::TriangleMesh back = mesh::MakeObject(dir + "/m.ply").mesh;  // read by Assimp
  EXPECT_EQ(back.triangles.size(), cube.triangles.size());
}

}  // namespace
}  // namespace aurora::eval
