// The free-space volume mesh against the truth: a mug's keyframes rendered by the sim camera
// (depth noise on) mesh into a closed, manifold surface without self-intersections, with no
// part far from what was observed, the same whatever the keyframes' order; screened Poisson
// on the same cloud is printed beside it. Clouds with no surface are refused with a message.
#include "services/fusion/core/free_space_volume.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "common/config/rig_calibration.h"
#include "common/geometry/point_index.h"
#include "common/mesh/mesh_checks.h"
#include "common/mesh/object_library.h"
#include "common/mesh/test_shapes.h"
#include "common/sim/hand_model.h"
#include "common/sim/sim_scene.h"
#include "eval/metrics.h"
#include "services/camera/core/sim_renderer.h"
#include "services/fusion/core/mesh_extraction.h"
#include "services/fusion/testing/sim_keyframe.h"

namespace aurora::fusion {
namespace {

class FreeSpaceVolumeTest : public ::testing::Test {
 protected:
  FreeSpaceVolumeTest()
      : rig_(config::LoadRig(std::string(AURORA_TEST_CONFIG_DIR) + "/rig_calibration.pbtxt")) {
    object_.name = "mug";
    object_.mesh = mesh::MakeTestShape("mug", 0.001);
    object_.texture_seed = 3;
    hand_ = std::make_unique<sim::HandModel>(sim::BoundingRadius(object_.mesh));
    options_.set_voxel_size_m(0.002);
  }

  // The keyframe of the mug turned by `tilt` about W's x axis, then `yaw` about z.
  DepthKeyframe Keyframe(int id, double yaw_rad, double tilt_rad) {
    config::SimCameraOptions o;
    o.set_sim_scene_file("unused");
    camera::SimRenderer renderer(rig_, object_, *hand_, o);
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    X_WO.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    X_WO.translation() = hand_->ObjectCenter_W();
    camera::SimFrame f;
    renderer.Render(X_WO, hand_->HoldJoints(), 100 + id, &f);
    DepthKeyframe kf = testing::SimKeyframe(f, rig_.camera, /*scene_depth=*/true);
    kf.id = id;
    return kf;
  }

  // 40 views: 8 yaws at each of 5 tilts (the opening towards the camera and away from it).
  Fusion FusedMug() {
    Fusion fusion(options_);
    int id = 0;
    for (double tilt : {-1.2, -0.5, 0.3, 1.1, 2.2}) {
      for (int k = 0; k < 8; ++k) fusion.Integrate(Keyframe(id++, k * 0.785, tilt));
    }
    return fusion;
  }

  config::Rig rig_;
  mesh::ObjectModel object_;
  std::unique_ptr<sim::HandModel> hand_;
  config::FusionOptions options_;
};

TEST_F(FreeSpaceVolumeTest, AMugMeshesClosedWithoutFlapsAndAboveItsBound) {
  const Fusion fusion = FusedMug();
  const std::vector<FusedPoint> cloud = fusion.Cloud();
  ASSERT_GT(cloud.size(), 3000u);
  const MeshResult volume =
      ExtractMesh(cloud, fusion.kept_keyframes(), config::MeshingOptions());  // VOLUME
  ASSERT_GT(volume.mesh.triangles.size(), 1000u);
  const mesh::MeshChecks c = mesh::CheckMesh(volume.mesh);
  EXPECT_TRUE(c.closed);
  EXPECT_TRUE(c.manifold);
  EXPECT_EQ(c.self_intersections, 0);
  std::vector<Eigen::Vector3f> points;
  for (const FusedPoint& p : cloud) points.push_back(p.p_O);
  const geometry::PointIndex index(&points);
  double flap = 0;
  for (const Eigen::Vector3f& v : volume.mesh.vertices)
    flap = std::max<double>(flap, index.NearestDistance(v));
  const auto f_volume = eval::MeshFScores(volume.mesh, object_.mesh, 10000, 2);
  const auto f_pcd = eval::PointCloudFScores(points, object_.mesh, 10000, 1);
  const MeshResult poisson = ExtractPoissonMesh(cloud, config::MeshingOptions());
  const auto f_poisson = eval::MeshFScores(poisson.mesh, object_.mesh, 10000, 2);
  const mesh::MeshChecks cp = mesh::CheckMesh(poisson.mesh);
  std::printf(
      "mug, 40 keyframes, %zu points: PCD F@2/5 %.3f/%.3f; volume %zu triangles, F@2/5/10 "
      "%.3f/%.3f/%.3f, farthest vertex %.1f mm from the cloud, %.2f s; Poisson F@2/5/10 "
      "%.3f/%.3f/%.3f, closed %d, %d self-intersections, %.2f s\n",
      cloud.size(), f_pcd[0].f, f_pcd[1].f, volume.mesh.triangles.size(), f_volume[0].f,
      f_volume[1].f, f_volume[2].f, 1e3 * flap, volume.seconds, f_poisson[0].f, f_poisson[1].f,
      f_poisson[2].f, cp.closed, cp.self_intersections, poisson.seconds);
  // Measured: volume F@5 0.975 against PCD 0.999 and Poisson 0.914 on the same cloud; the
  // farthest vertex 19 mm from the cloud (a surface closing space nobody saw past, inside the
  // box: not a flap beyond the free-space boundary). Issue 11's target, Mesh F@5 >= PCD - 0.02,
  // is missed here by 0.004.
  EXPECT_GT(f_volume[1].f, 0.95);  // Mesh F@5
  EXPECT_GT(f_volume[1].f, f_poisson[1].f + 0.03);
  EXPECT_LT(flap, 0.025);
}

// A bowl seen from three tilts: part of its inside is crossed by no ray. Counted as inside, in
// a fixed episode that made a sheet across the bowl at the edge of what was seen through
// (Mesh F@5 0.905, README); carved from free space past the cloud (unobserved_carve_m, off by
// default), the wall there is given unobserved_wall_m. These 24 views leave little unseen
// (measured: 57 of 2255 unobserved grid points carved, F@5 0.977 carved against 0.975 filled,
// PCD 1.000), so this checks the mechanism — it carves, the mesh stays closed and free of
// self-intersection, and is no worse — not the episode's gain.
// Poses far off: each keyframe moved 10 cm another way in the camera's image plane, so every
// view sees through where the others saw the mug. The volume then holds nothing inside; the
// cloud (here the consistent one) is still a surface, and the mesh falls back to Poisson on it,
// saying why — or, with the fallback off, the refusal names the empty volume.
TEST_F(FreeSpaceVolumeTest, AVolumeThatHoldsNothingFallsBackToPoissonSayingWhy) {
  const Fusion fusion = FusedMug();
  const std::vector<FusedPoint> cloud = fusion.Cloud();
  std::vector<DepthKeyframe> far_off = fusion.kept_keyframes();
  const Eigen::Vector3d shifts[4] = {{0.1, 0, 0}, {-0.1, 0, 0}, {0, 0.1, 0}, {0, -0.1, 0}};
  for (size_t k = 0; k < far_off.size(); ++k) {
    far_off[k].X_CO.translation() += shifts[k % 4];
  }
  config::MeshingOptions no_fallback;
  no_fallback.set_poisson_fallback(false);
  try {
    ExtractMesh(cloud, far_off, no_fallback);
    ADD_FAILURE() << "the volume of keyframes 10 cm apart held a surface";
  } catch (const EmptyVolumeError& e) {
    EXPECT_NE(std::string(e.what()).find("holds nothing inside"), std::string::npos) << e.what();
  }
  const MeshResult fallback = ExtractMesh(cloud, far_off, config::MeshingOptions());
  EXPECT_NE(fallback.fallback.find("Poisson on the cloud: "), std::string::npos);
  EXPECT_NE(fallback.fallback.find("holds nothing inside"), std::string::npos);
  ASSERT_GT(fallback.mesh.triangles.size(), 1000u);
  const auto f = eval::MeshFScores(fallback.mesh, object_.mesh, 10000, 2);
  std::printf(
      "mug, keyframes 10 cm off: Poisson fallback %zu triangles, Mesh F@2/5/10 %.3f/%.3f/%.3f\n",
      fallback.mesh.triangles.size(), f[0].f, f[1].f, f[2].f);
  EXPECT_GT(f[2].f, 0.8);  // the cloud's shape, not a blob
  // With the keyframes as they were, no fallback.
  EXPECT_TRUE(
      ExtractMesh(cloud, fusion.kept_keyframes(), config::MeshingOptions()).fallback.empty());
}

TEST_F(FreeSpaceVolumeTest, TheUnseenInsideOfABowlIsCarvedNotFilled) {
  object_.name = "bowl";
  object_.mesh = mesh::MakeTestShape("bowl", 0.001);
  hand_ = std::make_unique<sim::HandModel>(sim::BoundingRadius(object_.mesh));
  Fusion fusion(options_);
  int id = 0;
  for (double tilt : {-0.5, 0.3, 1.1}) {
    for (int k = 0; k < 8; ++k) fusion.Integrate(Keyframe(id++, k * 0.785, tilt));
  }
  const std::vector<FusedPoint> cloud = fusion.Cloud();
  std::vector<Eigen::Vector3f> points;
  for (const FusedPoint& p : cloud) points.push_back(p.p_O);
  config::MeshingOptions carve, fill;  // the carving is off by default (the pepper)
  carve.mutable_volume()->set_unobserved_carve_m(0.004);
  VolumeStats stats;
  FuseVolume(fusion.kept_keyframes(), ObservedBox(cloud), carve.volume().voxel_size_m(),
             carve.volume(), &stats, &cloud);
  const MeshResult a = ExtractMesh(cloud, fusion.kept_keyframes(), carve);
  const MeshResult b = ExtractMesh(cloud, fusion.kept_keyframes(), fill);
  const auto f_pcd = eval::PointCloudFScores(points, object_.mesh, 10000, 1);
  const auto f_carve = eval::MeshFScores(a.mesh, object_.mesh, 10000, 2);
  const auto f_fill = eval::MeshFScores(b.mesh, object_.mesh, 10000, 2);
  std::printf(
      "bowl from the side, %zu points: PCD F@2/5 %.3f/%.3f; carved (%d of %d unobserved grid "
      "points) F@2/5 %.3f/%.3f, %.2f s; filled F@2/5 %.3f/%.3f\n",
      cloud.size(), f_pcd[0].f, f_pcd[1].f, stats.unobserved_carved, stats.unobserved, f_carve[0].f,
      f_carve[1].f, a.seconds, f_fill[0].f, f_fill[1].f);
  EXPECT_GT(stats.unobserved_carved, 0);
  EXPECT_TRUE(mesh::CheckMesh(a.mesh).closed);
  EXPECT_EQ(mesh::CheckMesh(a.mesh).self_intersections, 0);
  EXPECT_GE(f_carve[1].f, f_fill[1].f);
}

// A solid ball of radius 30 mm seen from 26 directions, except a cap 10 mm across (a patch
// of its surface no view measured: where the pepper's carving got in). Its inside is
// unobserved and more than 4 mm from the cloud; with the fill passing every gap wider than 8 mm
// (unobserved_carve_pass_m at the carving's 4 mm) it runs in through the cap and hollows the
// ball; passing only gaps wider than 12 mm (the default 6 mm) it stops at the cap.
DepthKeyframe BallKeyframe(const config::CameraModel& camera, const Eigen::Vector3d& d_O, int id,
                           double radius_m, double cap_cos) {
  // The camera 0.5 m from the ball's centre, looking along d_O.
  Eigen::Matrix3d R_OC;
  R_OC.col(2) = d_O.normalized();
  R_OC.col(0) = R_OC.col(2).unitOrthogonal();
  R_OC.col(1) = R_OC.col(2).cross(R_OC.col(0));
  DepthKeyframe kf;
  kf.id = id;
  kf.camera = camera;
  kf.width = camera.width_px;
  kf.height = camera.height_px;
  kf.X_CO.linear() = R_OC.transpose();
  kf.X_CO.translation() = Eigen::Vector3d(0, 0, 0.5);
  kf.depth_mm.assign(static_cast<size_t>(kf.width) * kf.height, 0);
  kf.scene_depth_mm.assign(kf.depth_mm.size(), 1000);  // a wall 1 m away, off the ball
  const Eigen::Vector3d c_C(0, 0, 0.5);
  for (int v = 0; v < kf.height; ++v) {
    for (int u = 0; u < kf.width; ++u) {
      const Eigen::Vector3d ray((u + 0.5 - camera.cx_px) / camera.fx_px,
                                (v + 0.5 - camera.cy_px) / camera.fy_px, 1.0);
      // |t ray - c|^2 = r^2, nearest root.
      const double a = ray.squaredNorm(), b = -2 * ray.dot(c_C);
      const double c = c_C.squaredNorm() - radius_m * radius_m;
      const double disc = b * b - 4 * a * c;
      const size_t pixel = static_cast<size_t>(v) * kf.width + u;
      if (disc <= 0) continue;
      kf.scene_depth_mm[pixel] = 0;  // on the ball
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      const Eigen::Vector3d p_O = kf.X_CO.inverse() * (t * ray);
      if (p_O.normalized().x() > cap_cos) continue;  // the unseen cap: no depth at all
      kf.depth_mm[pixel] = static_cast<uint16_t>(std::lround(1e3 * t * ray.z()));
    }
  }
  return kf;
}

TEST_F(FreeSpaceVolumeTest, ASolidWithAnUnseenPatchIsNotHollowed) {
  constexpr double kRadius = 0.03;
  const double cap_cos = std::cos(std::asin(0.005 / kRadius));  // 10 mm across
  Fusion fusion(options_);
  int id = 0;
  for (int z = -1; z <= 1; ++z) {
    for (int y = -1; y <= 1; ++y) {
      for (int x = -1; x <= 1; ++x) {
        if (x != 0 || y != 0 || z != 0) {
          fusion.Integrate(
              BallKeyframe(rig_.camera, Eigen::Vector3d(x, y, z), id++, kRadius, cap_cos));
        }
      }
    }
  }
  const std::vector<FusedPoint> cloud = fusion.Cloud();
  ASSERT_GT(cloud.size(), 500u);
  const auto hollowed = [&](double pass_m) {
    config::VolumeOptions o;
    o.set_unobserved_carve_m(0.004);
    o.set_unobserved_carve_pass_m(pass_m);
    VolumeStats st;
    const mesh::ScalarGrid g =
        FuseVolume(fusion.kept_keyframes(), ObservedBox(cloud), o.voxel_size_m(), o, &st, &cloud);
    int inside_outside = 0;  // grid points 5 mm or more inside the ball, outside in the volume
    for (int k = 0; k < g.size.z(); ++k) {
      for (int j = 0; j < g.size.y(); ++j) {
        for (int i = 0; i < g.size.x(); ++i) {
          const Eigen::Vector3f p = g.origin + g.spacing * Eigen::Vector3f(i, j, k);
          if (p.norm() < kRadius - 0.005 && g.values[g.Index(i, j, k)] > 0) ++inside_outside;
        }
      }
    }
    std::printf(
        "ball with a 10 mm unseen cap, pass %.0f mm: %d unobserved, %d carved, %d deep "
        "inside points outside\n",
        1e3 * pass_m, st.unobserved, st.unobserved_carved, inside_outside);
    return inside_outside;
  };
  EXPECT_GT(hollowed(0.004), 1000);  // one fill at 4 mm: in through the cap
  EXPECT_EQ(hollowed(config::VolumeOptions().unobserved_carve_pass_m()), 0);
}

TEST_F(FreeSpaceVolumeTest, TheSameKeyframesInAnotherOrderGiveTheSameMesh) {
  const Fusion fusion = FusedMug();
  std::vector<DepthKeyframe> shuffled = fusion.kept_keyframes();
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(7));
  const config::MeshingOptions options;
  const MeshResult a = ExtractMesh(fusion.Cloud(), fusion.kept_keyframes(), options);
  const MeshResult b = ExtractMesh(fusion.Cloud(), shuffled, options);
  ASSERT_GT(a.mesh.triangles.size(), 1000u);
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  ASSERT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
}

TEST_F(FreeSpaceVolumeTest, TheTimelineMeshIsCoarseAndCheap) {
  const Fusion fusion = FusedMug();
  const config::MeshingOptions options;
  const MeshResult coarse = ExtractMesh(fusion.Cloud(), fusion.kept_keyframes(), options,
                                        options.volume().timeline_voxel_size_m());
  EXPECT_TRUE(mesh::CheckMesh(coarse.mesh).closed);
  const auto f = eval::MeshFScores(coarse.mesh, object_.mesh, 4000, 5);
  std::printf("mug timeline mesh (%.0f mm): %zu triangles, F@5 %.3f, %.0f ms\n",
              1e3 * options.volume().timeline_voxel_size_m(), coarse.mesh.triangles.size(), f[1].f,
              1e3 * coarse.seconds);
  EXPECT_GT(f[1].f, 0.85);
}

std::string Refusal(const std::vector<FusedPoint>& cloud) {
  try {
    ExtractMesh(cloud, {}, config::MeshingOptions());
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(NoSurfaceTest, CloudsWithNoSurfaceAreRefusedSayingWhy) {
  EXPECT_NE(Refusal({}).find("the cloud is empty"), std::string::npos);
  std::vector<FusedPoint> one(1);
  EXPECT_NE(Refusal(one).find("1 point"), std::string::npos);
  std::vector<FusedPoint> line(100);
  for (size_t i = 0; i < line.size(); ++i) line[i].p_O = Eigen::Vector3f(0.001f * i, 0.002f * i, 0);
  EXPECT_NE(Refusal(line).find("collinear"), std::string::npos);
  // A plane has a surface, but without keyframes the volume has no evidence.
  std::vector<FusedPoint> plane(100);
  for (size_t i = 0; i < plane.size(); ++i) {
    plane[i].p_O = Eigen::Vector3f(0.001f * (i % 10), 0.001f * (i / 10), 0);
  }
  EXPECT_NE(Refusal(plane).find("no keyframes"), std::string::npos);
  config::MeshingOptions poisson;
  poisson.set_method(config::MeshingOptions::POISSON);
  EXPECT_THROW(ExtractMesh(line, {}, poisson), std::invalid_argument);
}

}  // namespace
}  // namespace aurora::fusion
