#include "common/sim/sim_scene.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include "common/config/config_loader.h"
#include "common/mesh/mesh_io.h"
#include "common/mesh/object_library.h"

namespace aurora::sim {
namespace {

using ::testing::HasSubstr;

class SimSceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/aurora_scene_XXXXXX";
    dir_ = mkdtemp(tmpl);
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }
  std::string Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ + "/" + name) << text;
    return dir_ + "/" + name;
  }
  std::string dir_;
};

TEST_F(SimSceneTest, ABuiltInNameIsNeverTakenForAPath) {
  const SimScene s = LoadSimScene(Write("scene.pbtxt", "object: \"pepper\"\nseed: 9\n"));
  EXPECT_EQ(s.object.name, "pepper");
  EXPECT_EQ(s.seed, 9u);
  EXPECT_NEAR(s.object_radius_m, BoundingRadius(s.object.mesh), 1e-12);
  // Held above the palm, clear of it.
  EXPECT_GT(s.X_WO_initial.translation().z(), s.object_radius_m);
}

TEST_F(SimSceneTest, AUserMeshIsFoundRelativeToTheSceneFileAndScaled) {
  // A shape the project has no name for: an 8 x 2 x 1 cm bar, written as PLY.
  mesh::TriangleMesh bar = mesh::MakeObject("cube").mesh;
  for (Eigen::Vector3f& v : bar.vertices) v = v.cwiseProduct(Eigen::Vector3f(1.6f, 0.4f, 0.2f));
  mkdir((dir_ + "/meshes").c_str(), 0755);
  mesh::SaveMeshPly(dir_ + "/meshes/bar.ply", bar);
  const SimScene s =
      LoadSimScene(Write("scene.pbtxt", "object: \"meshes/bar.ply\"\nobject_size_m: 0.1\n"));
  const Eigen::AlignedBox3f box = mesh::ComputeStats(s.object.mesh).box;
  EXPECT_NEAR(box.sizes().maxCoeff(), 0.1, 1e-6);
  EXPECT_NEAR(box.sizes().minCoeff(), 0.1 / 8, 1e-6);
}

TEST_F(SimSceneTest, AnUnknownObjectNamesTheSceneFileAndTheKnownObjects) {
  const std::string path = Write("scene.pbtxt", "object: \"teapot\"\n");
  try {
    LoadSimScene(path);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ": field 'object'"));
    EXPECT_THAT(e.what(), HasSubstr("cube, corner_block, l_block, pepper, cylinder, cross_block"));
  }
}

TEST_F(SimSceneTest, AnUnreadableMeshIsRefusedWithItsName) {
  Write("broken.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");  // degenerate: collinear
  try {
    LoadSimScene(Write("scene.pbtxt", "object: \"broken.obj\"\n"));
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("broken.obj"));
  }
}

TEST(DeriveSeedTest, StreamsAreIndependentAndStable) {
  EXPECT_EQ(DeriveSeed(1, "hand.slip"), DeriveSeed(1, "hand.slip"));
  EXPECT_NE(DeriveSeed(1, "hand.slip"), DeriveSeed(1, "depth_noise"));
  EXPECT_NE(DeriveSeed(1, "hand.slip"), DeriveSeed(2, "hand.slip"));
}

}  // namespace
}  // namespace aurora::sim
