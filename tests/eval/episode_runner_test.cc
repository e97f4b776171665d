#include "eval/episode_runner.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "common/wire/cloud_wire.h"
#include "eval/metrics.h"

namespace aurora::eval {
namespace {

EpisodeSpec Spec(const std::string& dir) {
  EpisodeSpec s;
  s.object = "l_block";
  s.planner = "fixed";
  s.budget_s = 6;  // one segment
  s.config_dir = AURORA_TEST_CONFIG_DIR;
  s.work_dir = dir;
  return s;
}

TEST(EpisodeRunnerTest, ASeededInProcessEpisodeIsDeterministicAndEndsWithAMesh) {
  char t1[] = "/tmp/aurora_ep_XXXXXX";
  char t2[] = "/tmp/aurora_ep_XXXXXX";
  const EpisodeRecord a = RunInProcess(Spec(mkdtemp(t1)));
  const EpisodeRecord b = RunInProcess(Spec(mkdtemp(t2)));
  ASSERT_TRUE(a.finished && b.finished);
  ASSERT_EQ(a.plans.size(), 1u);           // one segment: the first action, then the budget
  EXPECT_EQ(a.plans[0].chosen_action, 3);  // +z first (Z-X-Y-Z-X)
  EXPECT_EQ(a.cloud.p_m, b.cloud.p_m);     // identical clouds
  EXPECT_EQ(a.mesh.vertex_m, b.mesh.vertex_m);
  EXPECT_GT(a.keyframes, 5);
  EXPECT_EQ(a.frames_missing, 0);
  EXPECT_GE(a.cloud_at_second.size(), 6u);
  const auto f = PointCloudFScores(wire::PointsFromLcm(a.cloud), a.truth.mesh, 5000, 1);
  EXPECT_GT(f[1].precision, 0.95);  // true poses: what is there is right
  std::system((std::string("rm -rf ") + t1 + " " + t2).c_str());
}

}  // namespace
}  // namespace aurora::eval
