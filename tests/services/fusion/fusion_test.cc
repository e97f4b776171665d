// Fusion against the truth: keyframes rendered by the sim camera of the cube at known poses
// fuse into points on the cube's surface, bounded by the voxel grid, with view directions
// towards the cameras.
#include "services/fusion/core/fusion.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <cmath>

#include "aurora/keyframe_request_t.hpp"
#include "aurora/service_status_t.hpp"
#include "common/config/rig_calibration.h"
#include "common/geometry/angles.h"
#include "common/mesh/object_library.h"
#include "common/sim/hand_model.h"
#include "common/sim/sim_scene.h"
#include "common/testing/service_fixture.h"
#include "common/wire/image_wire.h"
#include "services/camera/core/sim_renderer.h"
#include "services/fusion/core/mesh_extraction.h"
#include "services/fusion/fusion_service.h"
#include "services/fusion/testing/sim_keyframe.h"

namespace aurora::fusion {
namespace {

using geometry::kPi;

// Distance from p to the surface of the axis-aligned cube [-s/2, s/2]^3.
double CubeSurfaceDistance(const Eigen::Vector3f& p, double s) {
  const Eigen::Vector3d q = p.cast<double>().cwiseAbs() - Eigen::Vector3d::Constant(s / 2);
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return std::abs(outside + inside);
}

class FusionTest : public ::testing::Test {
 protected:
  FusionTest()
      : rig_(config::LoadRig(std::string(AURORA_TEST_CONFIG_DIR) + "/rig_calibration.pbtxt")),
        object_(mesh::MakeObject("cube")),
        hand_(sim::BoundingRadius(object_.mesh)) {
    options_.set_voxel_size_m(0.002);
  }

  // The keyframe the camera sees with the cube turned by `yaw` about W's z axis.
  DepthKeyframe Keyframe(double yaw_rad, bool noise_free, uint64_t seed = 1) {
    config::SimCameraOptions o;
    o.set_sim_scene_file("unused");
    o.set_noise_free(noise_free);
    camera::SimRenderer renderer(rig_, object_, hand_, o);
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    X_WO.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    X_WO.translation() = hand_.ObjectCenter_W();
    camera::SimFrame f;
    renderer.Render(X_WO, hand_.HoldJoints(), seed, &f);
    return testing::SimKeyframe(f, rig_.camera);
  }

  config::Rig rig_;
  mesh::ObjectModel object_;
  sim::HandModel hand_;
  config::FusionOptions options_;
};

TEST_F(FusionTest, NoiseFreeKeyframesFuseOntoTheSurface) {
  Fusion dut(options_);
  for (int k = 0; k < 8; ++k) dut.Integrate(Keyframe(k * kPi / 4, true));
  const std::vector<FusedPoint> cloud = dut.Cloud();
  ASSERT_GT(cloud.size(), 1500u);
  double worst = 0;
  for (const FusedPoint& p : cloud) {
    worst = std::max(worst, CubeSurfaceDistance(p.p_O, 0.05));
    EXPECT_NEAR(p.view_dir_O.norm(), 1.0f, 1e-4);
  }
  // 1 mm depth steps and a 2 mm voxel: within 1.5 mm everywhere.
  EXPECT_LT(worst, 0.0015);
  std::printf("noise-free: %zu points after 8 keyframes, worst distance %.2f mm\n", cloud.size(),
              1e3 * worst);
}

TEST_F(FusionTest, NoisyKeyframesStayCloseAndOutliersAreRemoved) {
  Fusion dut(options_);
  for (int k = 0; k < 8; ++k) dut.Integrate(Keyframe(k * kPi / 4, false, 10 + k));
  const std::vector<FusedPoint> cloud = dut.Cloud();
  std::vector<double> d;
  for (const FusedPoint& p : cloud) d.push_back(CubeSurfaceDistance(p.p_O, 0.05));
  std::sort(d.begin(), d.end());
  const double p95 = d[d.size() * 95 / 100];
  EXPECT_LT(d[d.size() / 2], 0.0015);  // sigma is 1.85 mm at 0.55 m; voxels average it down
  EXPECT_LT(p95, 0.004);
  EXPECT_LT(d.back(), 0.02);  // no flying pixels far from the surface
  std::printf("noisy: %zu points, median %.2f mm, p95 %.2f mm, max %.2f mm\n", cloud.size(),
              1e3 * d[d.size() / 2], 1e3 * p95, 1e3 * d.back());
}

TEST_F(FusionTest, MemoryIsBoundedByTheVoxelGrid) {
  Fusion dut(options_);
  const DepthKeyframe kf = Keyframe(0.3, false);
  dut.Integrate(kf);
  const size_t once = dut.size();
  for (int k = 0; k < 5; ++k) dut.Integrate(Keyframe(0.3, false, 100 + k));
  // The same view again and again: noise spreads into a few more voxels, not 6x as many.
  // (Six draws of the noise give 1.9-2.0x the voxels of one, over seeds, with the Mersenne
  // twister and with the counter-based draws alike: 2x was the edge of that spread.)
  EXPECT_LT(dut.size(), once * 5 / 2);
  EXPECT_EQ(dut.keyframes(), 6);
}

// Episodes back to back (integrate, mesh, reset) leave nothing behind: the heap in use after
// each reset is the same (a reset that kept the keyframes or the voxels would add ~1 MB per
// episode here). The first episode is not compared: libraries set up their statics in it.
TEST_F(FusionTest, AnEpisodeLeavesNoHeapBehindAfterItsReset) {
  std::vector<DepthKeyframe> keyframes;
  for (int k = 0; k < 4; ++k) keyframes.push_back(Keyframe(k * kPi / 2, false, 10 + k));
  Fusion dut(options_);
  std::vector<size_t> in_use;
  for (int episode = 0; episode < 4; ++episode) {
    for (const DepthKeyframe& kf : keyframes) dut.Integrate(kf);
    {
      const MeshResult mesh = ExtractMesh(dut.Cloud(), dut.kept_keyframes(), options_.meshing());
      EXPECT_GT(mesh.mesh.triangles.size(), 100u);
    }
    dut.Reset();
    in_use.push_back(mallinfo2().uordblks);
  }
  for (size_t e = 2; e < in_use.size(); ++e) {
    EXPECT_NEAR(static_cast<double>(in_use[e]), static_cast<double>(in_use[1]), 16 * 1024)
        << "episode " << e;
  }
  // And the episode's state is large enough that keeping it would show.
  for (const DepthKeyframe& kf : keyframes) dut.Integrate(kf);
  EXPECT_GT(static_cast<double>(mallinfo2().uordblks), in_use[1] + 256.0 * 1024);
}

TEST_F(FusionTest, ViewDirectionsPointTowardsTheCamera) {
  Fusion dut(options_);
  const DepthKeyframe kf = Keyframe(0.0, true);
  dut.Integrate(kf);
  const Eigen::Vector3f c_O = kf.X_CO.inverse().translation().cast<float>();
  for (const FusedPoint& p : dut.Cloud()) {
    EXPECT_GT(p.view_dir_O.dot((c_O - p.p_O).normalized()), 0.9999f);
  }
}

class FusionServiceBusTest : public testing::ServiceFixture<FusionService, config::FusionOptions> {
};

// A keyframe of a flat patch at depth_mm in the middle of a 64x48 image, camera 0.5 m from O.
aurora::keyframe_t PatchKeyframe(int32_t id, uint16_t depth_mm) {
  aurora::keyframe_t kf{};
  kf.utime = 1000 + id;
  kf.keyframe_id = id;
  kf.X_CO.q_AB_wxyz[0] = 1;
  kf.X_CO.p_AB_m[2] = 0.5;
  kf.depth_intrinsics.width_px = 64;
  kf.depth_intrinsics.height_px = 48;
  kf.depth_intrinsics.fx_px = kf.depth_intrinsics.fy_px = 60;
  kf.depth_intrinsics.cx_px = 32;
  kf.depth_intrinsics.cy_px = 24;
  image::Depth16 depth{64, 48, std::vector<uint16_t>(64 * 48, 0)};
  for (int v = 14; v < 34; ++v) {
    for (int u = 22; u < 42; ++u) depth.data[v * 64 + u] = depth_mm;
  }
  kf.depth = wire::EncodeDepth(depth, aurora::image_t::COMPRESSION_PNG, kf.utime);
  return kf;
}

TEST_F(FusionServiceBusTest, PublishesTheCloudAfterEachKeyframeWithItsUtime) {
  auto clouds = Capture<aurora::point_cloud_t>(channels::kFusedCloud);
  Start("voxel_size_m: 0.002\n");
  aurora::keyframe_t kf = PatchKeyframe(4, 550);  // a flat patch at 0.55 m
  kf.utime = 777;
  Publish(channels::kKeyframe, kf);
  aurora::keyframe_t bad = kf;
  bad.keyframe_id = 5;
  bad.depth_intrinsics.width_px = 65;  // does not match the image
  Publish(channels::kKeyframe, bad);
  ASSERT_TRUE(SpinUntil(
      [&] { return clouds->size() == 1 && status_->CounterValue("keyframes_refused") == 1; }));
  const aurora::point_cloud_t& c = clouds->front();
  EXPECT_EQ(c.utime, 777);
  EXPECT_EQ(c.last_keyframe_id, 4);
  EXPECT_EQ(c.num_keyframes, 1);
  ASSERT_GT(c.num_points, 10);
  EXPECT_EQ(c.num_view_dirs, c.num_points);
  for (const auto& p : c.p_m) EXPECT_NEAR(p[2], 0.05, 1e-3);  // z_O = 0.55 - 0.5
}

TEST_F(FusionServiceBusTest, EachKeyframeIsIntegratedOnceAndTheCloudSaysWhichItHolds) {
  auto clouds = Capture<aurora::point_cloud_t>(channels::kFusedCloud);
  Start("voxel_size_m: 0.002\n");
  Publish(channels::kKeyframe, PatchKeyframe(0, 550));
  Publish(channels::kKeyframe, PatchKeyframe(2, 560));  // 1 is missing
  Publish(channels::kKeyframe, PatchKeyframe(0, 550));  // a repeat
  ASSERT_TRUE(SpinUntil(
      [&] { return clouds->size() == 2 && status_->CounterValue("keyframes_duplicate") == 1; }));
  EXPECT_EQ((*clouds)[0].keyframes_through, 1);
  EXPECT_EQ((*clouds)[1].keyframes_through, 1);  // 0 and 2: not yet all below 3
  EXPECT_EQ((*clouds)[1].num_keyframes, 2);
  Publish(channels::kKeyframe, PatchKeyframe(1, 570));
  ASSERT_TRUE(SpinUntil([&] { return clouds->size() == 3; }));
  EXPECT_EQ((*clouds)[2].keyframes_through, 3);
  EXPECT_EQ((*clouds)[2].num_keyframes, 3);
  EXPECT_EQ((*clouds)[2].utime, 1002);  // the latest keyframe in it, not the last to arrive
}

TEST_F(FusionServiceBusTest, AsksForKeyframesThePosesAnnounceButThatNeverCame) {
  auto requests = Capture<aurora::keyframe_request_t>(channels::kKeyframeRequest);
  auto clouds = Capture<aurora::point_cloud_t>(channels::kFusedCloud);
  Start("voxel_size_m: 0.002\nkeyframe_request_period_s: 0.05\n");
  Publish(channels::kKeyframe, PatchKeyframe(1, 550));
  aurora::object_pose_t pose{};
  pose.utime = 1003;
  pose.num_keyframes = 3;  // 0 and 2 were lost (or sent before fusion listened)
  Publish(channels::kObjectPose, pose);
  ASSERT_TRUE(SpinUntil([&] { return !requests->empty(); }, 2.0));
  EXPECT_EQ(requests->front().keyframe_id, (std::vector<int32_t>{0, 2}));
  EXPECT_EQ(requests->front().num_ids, 2);
  EXPECT_EQ(requests->front().requester, "fusion");
  // They come: no more requests after that.
  Publish(channels::kKeyframe, PatchKeyframe(0, 550));
  Publish(channels::kKeyframe, PatchKeyframe(2, 550));
  ASSERT_TRUE(SpinUntil([&] { return clouds->size() == 3; }));
  EXPECT_EQ(clouds->back().keyframes_through, 3);
  const size_t asked = requests->size();
  Spin(0.3);
  EXPECT_EQ(requests->size(), asked);
  EXPECT_GE(status_->CounterValue("keyframes_requested"), 2);
}

TEST_F(FusionServiceBusTest, AnEpisodeStartBeginsANewCloudAndLeavesOlderKeyframesBehind) {
  auto clouds = Capture<aurora::point_cloud_t>(channels::kFusedCloud);
  auto requests = Capture<aurora::keyframe_request_t>(channels::kKeyframeRequest);
  Start("voxel_size_m: 0.002\nkeyframe_request_period_s: 0.05\n");
  for (int32_t id = 0; id < 3; ++id) Publish(channels::kKeyframe, PatchKeyframe(id, 550));
  ASSERT_TRUE(SpinUntil([&] { return clouds->size() == 3; }));
  aurora::episode_control_t start{};
  start.utime = 5000;  // the new episode's start
  start.command = aurora::episode_control_t::COMMAND_START;
  start.episode_id = "s-2";
  Publish(channels::kEpisode, start);
  // The old episode's keyframe 1 resent late, and an old pose announcing 3: left behind.
  Publish(channels::kKeyframe, PatchKeyframe(1, 550));
  aurora::object_pose_t old_pose{};
  old_pose.utime = 1002;
  old_pose.num_keyframes = 3;
  Publish(channels::kObjectPose, old_pose);
  // The new episode's first keyframe, id 0 again.
  aurora::keyframe_t kf = PatchKeyframe(0, 600);
  kf.utime = 5100;
  Publish(channels::kKeyframe, kf);
  ASSERT_TRUE(SpinUntil([&] { return clouds->size() == 4; }));
  EXPECT_EQ(status_->CounterValue("keyframes_of_earlier_episode"), 1);
  const aurora::point_cloud_t& c = clouds->back();
  EXPECT_EQ(c.num_keyframes, 1);
  EXPECT_EQ(c.keyframes_through, 1);
  EXPECT_EQ(c.utime, 5100);
  ASSERT_GT(c.num_points, 10);
  for (const auto& p : c.p_m) EXPECT_NEAR(p[2], 0.1, 1e-3);  // only the new patch (0.6 m)
  // The START repeated (same id) does not start it again.
  Publish(channels::kEpisode, start);
  aurora::keyframe_t kf1 = PatchKeyframe(1, 600);
  kf1.utime = 5200;
  Publish(channels::kKeyframe, kf1);
  ASSERT_TRUE(SpinUntil([&] { return clouds->size() == 5; }));
  EXPECT_EQ(clouds->back().keyframes_through, 2);
  // Nothing asked for: the old pose's count was not taken as the new episode's.
  Spin(0.2);
  EXPECT_TRUE(requests->empty());
}

// A STOP whose cloud cannot be meshed (here: no keyframe at all) is answered with an empty
// mesh, so that the planner and a runner waiting for the episode's mesh end it; the status
// says why. A repeated STOP gets the same answer without meshing again.
TEST_F(FusionServiceBusTest, AStopWithNothingToMeshIsAnsweredWithAnEmptyMesh) {
  auto meshes = Capture<aurora::mesh_t>(channels::kMesh);
  Start("voxel_size_m: 0.002\n");
  aurora::episode_control_t stop{};
  stop.utime = 2000;
  stop.command = aurora::episode_control_t::COMMAND_STOP;
  Publish(channels::kEpisode, stop);
  ASSERT_TRUE(SpinUntil([&] { return meshes->size() == 1; }));
  EXPECT_EQ(meshes->front().num_vertices, 0);
  EXPECT_EQ(meshes->front().num_triangles, 0);
  EXPECT_FALSE(meshes->front().watertight);
  EXPECT_EQ(status_->CounterValue("meshes_empty"), 1);
  EXPECT_EQ(status_->CounterValue("meshes"), 0);
  Publish(channels::kEpisode, stop);
  ASSERT_TRUE(SpinUntil([&] { return meshes->size() == 2; }));
  EXPECT_EQ(status_->CounterValue("meshes_empty"), 1);
  EXPECT_EQ(status_->CounterValue("meshes_resent"), 1);
  // Once there is something to mesh, a STOP meshes it.
  for (int32_t id = 0; id < 3; ++id) Publish(channels::kKeyframe, PatchKeyframe(id, 550 + 5 * id));
  ASSERT_TRUE(SpinUntil([&] { return status_->CounterValue("keyframes_through") == 3; }));
  Publish(channels::kEpisode, stop);
  ASSERT_TRUE(SpinUntil([&] { return meshes->size() == 3; }));
  EXPECT_EQ(status_->CounterValue("meshes") + status_->CounterValue("meshes_empty"), 2);
}

// Four views of one flat 7 cm patch whose poses are 10 cm apart (poses far off): each view
// sees through (its scene depth, the background at 1 m) where the others saw the patch, so the
// free-space volume holds nothing inside. The STOP is answered with the Poisson fallback's
// mesh, and fusion's status says why before the mesh comes.
TEST_F(FusionServiceBusTest, AVolumeThatHoldsNothingIsMeshedByTheFallbackSayingWhy) {
  auto meshes = Capture<aurora::mesh_t>(channels::kMesh);
  auto statuses = Capture<aurora::service_status_t>(channels::kStatus);
  Start("voxel_size_m: 0.002\n");
  const double shifts[4][2] = {{0.1, 0}, {-0.1, 0}, {0, 0.1}, {0, -0.1}};
  for (int32_t id = 0; id < 4; ++id) {
    aurora::keyframe_t kf = PatchKeyframe(id, 550);
    kf.X_CO.p_AB_m[0] = shifts[id][0];
    kf.X_CO.p_AB_m[1] = shifts[id][1];
    // An 8 x 8 pixel patch (7 cm at 0.55 m): 10 cm is 11 pixels, off the others' patches.
    image::Depth16 depth{64, 48, std::vector<uint16_t>(64 * 48, 0)};
    image::Depth16 scene{64, 48, std::vector<uint16_t>(64 * 48, 1000)};
    for (int v = 20; v < 28; ++v) {
      for (int u = 28; u < 36; ++u) {
        depth.data[v * 64 + u] = 550;
        scene.data[v * 64 + u] = 0;  // the patch's own pixels
      }
    }
    kf.depth = wire::EncodeDepth(depth, aurora::image_t::COMPRESSION_PNG, kf.utime);
    kf.scene_depth = wire::EncodeDepth(scene, aurora::image_t::COMPRESSION_PNG, kf.utime);
    kf.has_scene_depth = true;
    Publish(channels::kKeyframe, kf);
  }
  ASSERT_TRUE(SpinUntil([&] { return status_->CounterValue("keyframes_through") == 4; }));
  aurora::episode_control_t stop{};
  stop.utime = 2000;
  stop.command = aurora::episode_control_t::COMMAND_STOP;
  Publish(channels::kEpisode, stop);
  ASSERT_TRUE(SpinUntil([&] { return meshes->size() == 1; }, 20.0));
  EXPECT_GT(meshes->front().num_triangles, 100);
  EXPECT_EQ(status_->CounterValue("meshes_fallback"), 1);
  EXPECT_EQ(status_->CounterValue("meshes_empty"), 0);
  // The reason was on the bus before the mesh.
  const std::string reason = std::string(kMeshFallbackStatusPrefix) + "Poisson on the cloud: ";
  bool said = false;
  for (const auto& s : *statuses) said |= s.last_error.rfind(reason, 0) == 0;
  EXPECT_TRUE(said);
}

}  // namespace
}  // namespace aurora::fusion
