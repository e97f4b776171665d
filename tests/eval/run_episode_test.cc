#include "eval/run_episode.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

namespace aurora::eval {
namespace {

class RunEpisodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char t[] = "/tmp/aurora_run_XXXXXX";
    dir_ = mkdtemp(t);
    request_.spec.object = "l_block";
    request_.spec.planner = "fixed";
    request_.spec.budget_s = 6;  // one segment
    request_.spec.config_dir = AURORA_TEST_CONFIG_DIR;
    request_.out_dir = dir_;
    request_.in_process = true;
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }

  std::string dir_;
  RunRequest request_;
};

// The wall-clock limit is the mode's default unless the request sets one, and an in-process
// episode that cannot finish within it ends unfinished (no mesh) instead of running on.
TEST_F(RunEpisodeTest, TheWallClockLimitIsTheModesDefaultOrTheRequestsAndIsKept) {
  EXPECT_DOUBLE_EQ(WallLimitS(request_), kInProcessWallLimitS);
  RunRequest multi = request_;
  multi.in_process = false;
  EXPECT_DOUBLE_EQ(WallLimitS(multi), kMultiProcessWallLimitS);
  RunRequest tight = request_;
  tight.wall_limit_s = 0.3;  // a 6 s episode takes more than 0.3 s of wall time anywhere
  EXPECT_DOUBLE_EQ(WallLimitS(tight), 0.3);
  std::string log;
  const EpisodeRecord r = RunEpisode(tight, &log);
  EXPECT_FALSE(r.finished);
  EXPECT_LT(r.wall_s, 60.0);  // gave up at the limit, not at the default (300 s)
}

TEST_F(RunEpisodeTest, AGoodRequestIsAccepted) { EXPECT_EQ(CheckRunRequest(request_), ""); }

TEST_F(RunEpisodeTest, BadRequestsSayWhatIsWrong) {
  RunRequest r = request_;
  r.out_dir.clear();
  EXPECT_EQ(CheckRunRequest(r), "--out DIR is required");
  r = request_;
  r.spec.budget_s = 0;
  EXPECT_EQ(CheckRunRequest(r), "--budget-s must be > 0");
  r = request_;
  r.spec.planner = "magic";
  const std::string unknown = CheckRunRequest(r);
  EXPECT_NE(unknown.find("unknown planner 'magic'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("fixed"), std::string::npos) << unknown;  // the built ones are listed
  r = request_;
  r.in_process = false;
  r.spec.rollouts = true;
  EXPECT_NE(CheckRunRequest(r).find("need --in-process"), std::string::npos);
  r.spec.rollouts = false;
  r.spec.planner = "oracle";
  EXPECT_NE(CheckRunRequest(r).find("need --in-process"), std::string::npos);
}

TEST_F(RunEpisodeTest, TheOutDirMustBeWritableAndFreeOfAnEarlierRecording) {
  EXPECT_EQ(PrepareOutDir(dir_ + "/new", true), "");
  struct stat st;
  EXPECT_EQ(stat((dir_ + "/new").c_str(), &st), 0);
  EXPECT_NE(PrepareOutDir("/proc/aurora-no-such-dir", false).find("cannot write"),
            std::string::npos);
  mkdir((dir_ + "/new/run").c_str(), 0755);
  EXPECT_NE(PrepareOutDir(dir_ + "/new", true).find("earlier recording"), std::string::npos);
  EXPECT_EQ(PrepareOutDir(dir_ + "/new", false), "");  // in process nothing is recorded there
}

TEST_F(RunEpisodeTest, AMissingLogIsRefused) {
  EXPECT_THROW(LoadRecordedSession(dir_ + "/nope.lcmlog"), LogError);
}

TEST_F(RunEpisodeTest, AnInProcessEpisodeIsWrittenUp) {
  std::string log = "stale";
  const EpisodeRecord r = RunEpisode(request_, &log);
  ASSERT_TRUE(r.finished);
  EXPECT_EQ(log, "");  // nothing recorded in process
  const ReportInfo info = InfoFor(request_, log);
  EXPECT_EQ(info.mode, "in-process");
  const EpisodeScores s = ScoreAndWriteReport(dir_, info, r);
  ASSERT_EQ(s.pcd.size(), 3u);
  std::ifstream in(dir_ + "/report.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["object"], "l_block");
  EXPECT_EQ(j["planner"], "fixed");
  EXPECT_EQ(j["mode"], "in-process");
  // F-scores to 4 decimals, the same as scored.
  EXPECT_NEAR(j["pcd_fscore"]["5mm"].get<double>(), s.pcd[1].f, 5e-5);
  EXPECT_NEAR(j["mesh_fscore"]["10mm"].get<double>(), s.mesh[2].f, 5e-5);
  ASSERT_EQ(j["plan_steps"].size(), r.plans.size());
  ASSERT_EQ(j["plan_steps"].size(), 1u);
  EXPECT_EQ(j["plan_steps"][0]["action"], "+z");
  EXPECT_EQ(j["timeline"].size(), s.f5_at_second.size());
  EXPECT_TRUE(j["rollouts"]["regret_f5_sum"].is_null());
  EXPECT_EQ(j["frames"]["keyframes"].get<int64_t>(), r.keyframes);
  const std::string line = SummaryLine(info, r, s, dir_);
  EXPECT_NE(line.find("l_block / fixed (in-process): PCD F@2/5/10"), std::string::npos) << line;
  for (const char* file : {"report.md", "f5.png", "q95.png", "mesh.png", "mesh.ply", "fused.ply"}) {
    EXPECT_TRUE(std::ifstream(dir_ + "/" + file).good()) << file;
  }
}

}  // namespace
}  // namespace aurora::eval
