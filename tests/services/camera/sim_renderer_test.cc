// The simulated camera: rendered depth against analytic ray casting of a known shape, the
// mask as the projection of the object, frame conventions, noise statistics, determinism.
#include "services/camera/core/sim_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/config/rig_calibration.h"
#include "common/mesh/object_library.h"
#include "common/sim/hand_model.h"
#include "common/sim/sim_scene.h"
#include "common/wire/image_wire.h"
#include "common/wire/pose_wire.h"
#include "services/camera/camera_service.h"
#include "services/camera/core/depth_noise.h"

namespace aurora::camera {
namespace {

// Distance along the unit ray d (from the origin) to the axis-aligned cube
// [-s/2, s/2]^3 posed at X_CO, or -1 (slab method, in the object frame).
double RayCube(const Eigen::Isometry3d& X_CO, double side, const Eigen::Vector3d& d_C) {
  const Eigen::Isometry3d X_OC = X_CO.inverse();
  const Eigen::Vector3d o = X_OC.translation();
  const Eigen::Vector3d d = X_OC.linear() * d_C;
  double t0 = -1e18, t1 = 1e18;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (std::abs(o[k]) > side / 2) return -1;
      continue;
    }
    double a = (-side / 2 - o[k]) / d[k], b = (side / 2 - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1 && t0 > 0 ? t0 : -1;
}

class SimCameraTest : public ::testing::Test {
 protected:
  SimCameraTest()
      : rig_(config::LoadRig(std::string(AURORA_TEST_CONFIG_DIR) + "/rig_calibration.pbtxt")),
        object_(mesh::MakeObject("cube")),
        hand_(sim::BoundingRadius(object_.mesh)) {
    side_ = object_.mesh.vertices.empty() ? 0 : 2 * std::abs(object_.mesh.vertices[0].x());
    // Turned so that three faces and their edges are in view.
    X_WO_.linear() = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                         .toRotationMatrix();
    X_WO_.translation() = hand_.ObjectCenter_W();
  }
  Eigen::Vector3d Ray(int u, int v) const {
    return Eigen::Vector3d((u + 0.5 - rig_.camera.cx_px) / rig_.camera.fx_px,
                           (v + 0.5 - rig_.camera.cy_px) / rig_.camera.fy_px, 1.0)
        .normalized();
  }
  config::SimCameraOptions Options(bool noise_free) const {
    config::SimCameraOptions o;
    o.set_sim_scene_file("unused");
    o.set_noise_free(noise_free);
    return o;
  }

  config::Rig rig_;
  mesh::ObjectModel object_;
  sim::HandModel hand_;
  double side_ = 0;
  Eigen::Isometry3d X_WO_ = Eigen::Isometry3d::Identity();
};

TEST_F(SimCameraTest, TrueDepthAndMaskMatchAnalyticRayCastingOfTheCube) {
  SimRenderer dut(rig_, object_, hand_, Options(true));
  SimFrame f;
  dut.Render(X_WO_, hand_.HoldJoints(), 1, &f);
  const Eigen::Isometry3d X_CO = rig_.X_WC.inverse() * X_WO_;
  EXPECT_TRUE(f.X_CO.isApprox(X_CO, 1e-12));
  ASSERT_NEAR(side_, 0.05, 1e-6);

  const int w = rig_.camera.width_px, h = rig_.camera.height_px;
  int hits = 0, visible = 0, occluded = 0, mismatched = 0;
  double max_err_m = 0;
  Eigen::Vector2d sum_uv(0, 0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const Eigen::Vector3d d = Ray(u, v);
      const double t = RayCube(X_CO, side_, d);
      const bool in_mask = f.mask.data[i] != 0;
      if (t < 0) {
        mismatched += in_mask;  // object where the analytic cube is not
        continue;
      }
      ++hits;
      sum_uv += Eigen::Vector2d(u, v);
      const double z = t * d.z();
      if (in_mask) {
        ++visible;
        max_err_m = std::max(max_err_m, std::abs(f.true_depth_m[i] - z));
      } else if (f.true_depth_m[i] < z - 1e-4) {
        ++occluded;  // a finger in front: not the object's projection
      } else {
        ++mismatched;
      }
    }
  }
  EXPECT_GT(hits, 1500);                  // a 5 cm cube at ~0.55 m
  EXPECT_GT(visible, hits / 2);           // the hand hides some, not most
  EXPECT_LT(max_err_m, 1e-4);             // ray casting agrees with the slab method
  EXPECT_LE(mismatched, hits / 200 + 4);  // mask = projection minus occlusion (edges)
  // X_CO conventions: the cube centre projects to the centroid of its analytic silhouette.
  const Eigen::Vector3d c = X_CO.translation();
  const Eigen::Vector2d centre(rig_.camera.fx_px * c.x() / c.z() + rig_.camera.cx_px,
                               rig_.camera.fy_px * c.y() / c.z() + rig_.camera.cy_px);
  EXPECT_LT((sum_uv / hits - Eigen::Vector2d(0.5, 0.5) - centre).norm(), 1.5);
  std::printf("cube: %d px, %d visible, %d behind fingers, max depth error %.2g m\n", hits, visible,
              occluded, max_err_m);
}

TEST_F(SimCameraTest, MeasuredDepthFollowsTheNoiseModel) {
  config::SimCameraOptions options = Options(false);
  options.mutable_depth_noise()->set_dropout_prob(0);
  options.mutable_depth_noise()->set_flying_pixel_prob(0);
  SimRenderer dut(rig_, object_, hand_, options);
  const DepthNoiseModel model(options.depth_noise(), rig_.depth_min_m, rig_.depth_max_m, false);
  std::vector<double> frame_means;
  double sum_sq = 0;
  int64_t n = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    SimFrame f;
    dut.Render(X_WO_, hand_.HoldJoints(), seed, &f);
    double frame_sum = 0;
    int frame_n = 0;
    for (size_t i = 0; i < f.mask.data.size(); ++i) {
      if (!f.mask.data[i] || f.depth.data[i] == 0) continue;
      const double e = f.depth.data[i] / 1000.0 - f.true_depth_m[i];
      frame_sum += e;
      ++frame_n;
    }
    ASSERT_GT(frame_n, 500);
    const double mean = frame_sum / frame_n;
    frame_means.push_back(mean);
    for (size_t i = 0; i < f.mask.data.size(); ++i) {
      if (!f.mask.data[i] || f.depth.data[i] == 0) continue;
      const double e = f.depth.data[i] / 1000.0 - f.true_depth_m[i] - mean;
      sum_sq += e * e;
      ++n;
    }
  }
  // Within a frame: sigma0 + sigma_rel z, plus 1 mm rounding (variance 1/12 mm^2).
  const double z = (rig_.X_WC.inverse() * X_WO_).translation().z();
  const double sigma = model.Sigma_m(z);
  const double expected = std::sqrt(sigma * sigma + 1e-6 / 12);
  const double measured = std::sqrt(sum_sq / n);
  EXPECT_NEAR(measured, expected, 0.1 * expected);
  // Between frames: the per-frame bias, N(0, bias_sigma).
  double m = 0, v = 0;
  for (double x : frame_means) m += x / frame_means.size();
  for (double x : frame_means) v += (x - m) * (x - m) / (frame_means.size() - 1);
  const double bias = options.depth_noise().bias_sigma_mm() / 1000.0;
  EXPECT_NEAR(std::sqrt(v), bias, 0.45 * bias);
  EXPECT_LT(std::abs(m), 3 * bias / std::sqrt(frame_means.size()) + 2e-4);
  std::printf(
      "depth noise at z=%.3f m: sigma %.2f mm measured, %.2f mm expected; bias sd %.2f mm\n", z,
      1e3 * measured, 1e3 * expected, 1e3 * std::sqrt(v));
}

TEST_F(SimCameraTest, AFrameIsAPureFunctionOfPoseJointsAndSeed) {
  SimRenderer a(rig_, object_, hand_, Options(false));
  SimRenderer b(rig_, object_, hand_, Options(false));
  SimFrame fa, fb, fc;
  const sim::JointVector q = hand_.GaitJoints(sim::Axis::kPosZ, 0.7);
  a.Render(X_WO_, q, 42, &fa);
  b.Render(X_WO_, q, 42, &fb);
  a.Render(X_WO_, q, 43, &fc);
  EXPECT_EQ(fa.depth.data, fb.depth.data);
  EXPECT_EQ(fa.color.data, fb.color.data);
  EXPECT_EQ(fa.mask.data, fb.mask.data);
  EXPECT_NE(fa.depth.data, fc.depth.data);
}

TEST_F(SimCameraTest, AReusedFrameIsTheSameAsAFreshOne) {
  // Render puts back only the previous frame's rect of a reused frame: the object moved
  // away must leave nothing behind.
  SimRenderer dut(rig_, object_, hand_, Options(false));
  Eigen::Isometry3d X_WO_moved = X_WO_;
  X_WO_moved.translation() += Eigen::Vector3d(0.04, -0.03, 0.02);
  const sim::JointVector q = hand_.GaitJoints(sim::Axis::kPosZ, 0.3);
  SimFrame reused, fresh;
  dut.Render(X_WO_, hand_.HoldJoints(), 7, &reused);
  dut.Render(X_WO_moved, q, 8, &reused);
  dut.Render(X_WO_moved, q, 8, &fresh);
  EXPECT_EQ(reused.color.data, fresh.color.data);
  EXPECT_EQ(reused.depth.data, fresh.depth.data);
  EXPECT_EQ(reused.mask.data, fresh.mask.data);
  EXPECT_EQ(reused.true_depth_m, fresh.true_depth_m);
}

TEST_F(SimCameraTest, TheWireFrameRoundTripsPoseAndImagesCompressed) {
  SimRenderer dut(rig_, object_, hand_, Options(false));
  SimFrame f;
  dut.Render(X_WO_, hand_.HoldJoints(), 5, &f);
  CameraFrame frame;
  frame.camera = rig_.camera;
  frame.color = f.color;
  frame.depth = f.depth;
  frame.mask = f.mask;
  frame.X_CO = f.X_CO;
  const aurora::rgbd_frame_t msg =
      ToLcm(frame, "k", aurora::rgbd_frame_t::SOURCE_SIM, 123, 7, 7, /*compressed=*/true);
  EXPECT_EQ(msg.color.compression, aurora::image_t::COMPRESSION_JPEG);
  EXPECT_EQ(msg.depth.compression, aurora::image_t::COMPRESSION_PNG);
  EXPECT_LT(msg.getEncodedSize(), 600000);                     // vs 2.2 MB raw
  EXPECT_EQ(wire::DecodeDepth(msg.depth).data, f.depth.data);  // lossless
  EXPECT_EQ(wire::DecodeMask(msg.mask_true).data, f.mask.data);
  const image::Rgb8 colour = wire::DecodeRgb(msg.color);
  double err = 0;
  for (size_t i = 0; i < colour.data.size(); ++i) err += std::abs(colour.data[i] - f.color.data[i]);
  EXPECT_LT(err / colour.data.size(), 4.0);  // JPEG q90: a few grey levels
  EXPECT_TRUE(wire::FromLcm(msg.X_CO_true).isApprox(f.X_CO, 1e-9));
}

TEST(DepthNoiseTest, RangeIncidenceAndFlyingPixels) {
  config::DepthNoiseOptions o;
  o.set_flying_pixel_prob(1.0);
  o.set_dropout_prob(0);
  const DepthNoiseModel dut(o, 0.5, 3.86, false);
  const int w = 8;
  // Columns: 0-3 a surface at 0.6 m, 4-7 one at 1.5 m; row 1 seen at grazing incidence.
  std::vector<float> z(w * 3), cosi(w * 3, 1.0f);
  for (int v = 0; v < 3; ++v) {
    for (int u = 0; u < w; ++u) z[v * w + u] = u < 4 ? 0.6f : 1.5f;
  }
  for (int u = 0; u < w; ++u) cosi[w + u] = 0.1f;  // ~84 degrees
  z[2 * w + 7] = 4.5f;                             // beyond the range
  std::vector<uint16_t> out(w * 3, 9999);
  dut.Apply(z, cosi, w, PixelRect{0, 0, w, 3}, 0.0, /*noise_seed=*/3, &out);
  for (int u = 0; u < w; ++u) EXPECT_EQ(out[w + u], 0) << "grazing incidence gives no return";
  EXPECT_EQ(out[2 * w + 7], 0) << "beyond the range";
  EXPECT_GT(out[3], 620);  // the edge pixel of the near surface flies towards the far one
  EXPECT_LT(out[3], 1500);
  EXPECT_NEAR(out[1], 600, 10);
  EXPECT_EQ(ToMillimetres(0.4, 0.5, 3.86), 0);
  EXPECT_EQ(ToMillimetres(1.2344, 0.5, 3.86), 1234);
}

TEST(DepthNoiseTest, TheCounterBasedDrawsHaveTheModelsStatisticsAndAreDeterministic) {
  // sigma = 20 mm (1 mm rounding is then negligible), no bias, 1 % dropouts, no flying pixels
  // (a flat wall has no depth jumps).
  config::DepthNoiseOptions o;
  o.set_sigma0_mm(20);
  o.set_sigma_rel(0);
  o.set_bias_sigma_mm(0);
  o.set_dropout_prob(0.01);
  const DepthNoiseModel dut(o, 0.5, 3.86, false);
  const int w = 400, h = 250;
  const std::vector<float> z(w * h, 1.5f), cosi(w * h, 1.0f);
  std::vector<uint16_t> a(w * h), b(w * h), c(w * h);
  dut.Apply(z, cosi, w, PixelRect{0, 0, w, h}, 0.0, 11, &a);
  dut.Apply(z, cosi, w, PixelRect{0, 0, w, h}, 0.0, 11, &b);
  dut.Apply(z, cosi, w, PixelRect{0, 0, w, h}, 0.0, 12, &c);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // A pixel's draw depends on (seed, pixel) only, not on the rectangle.
  std::vector<uint16_t> part(w * h, 0);
  dut.Apply(z, cosi, w, PixelRect{100, 50, 180, 90}, 0.0, 11, &part);
  EXPECT_EQ(part[70 * w + 150], a[70 * w + 150]);
  EXPECT_EQ(part[89 * w + 100], a[89 * w + 100]);

  const double sigma = dut.Sigma_m(1.5);
  ASSERT_DOUBLE_EQ(sigma, 0.02);
  double sum = 0, sum_sq = 0;
  int n = 0, dropped = 0, within_1 = 0, within_2 = 0;
  for (uint16_t mm : a) {
    if (mm == 0) {
      ++dropped;
      continue;
    }
    const double e = mm / 1000.0 - 1.5;
    sum += e;
    sum_sq += e * e;
    within_1 += std::abs(mm - 1500) <= 20;  // |z + sigma n - 1.5 m| < 20.5 mm before rounding
    within_2 += std::abs(mm - 1500) <= 40;
    ++n;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_LT(std::abs(mean), 4 * sigma / std::sqrt(n));  // 0 within 4 standard errors
  EXPECT_NEAR(sd, std::sqrt(sigma * sigma + 1e-6 / 12), 0.01 * sigma);
  EXPECT_NEAR(dropped / double(w * h), 0.01, 0.002);
  // The shape: a Gaussian's share within 1 sigma (68 %) and 2 sigma (95 %), counted on the
  // 1 mm steps.
  EXPECT_NEAR(within_1 / double(n), std::erf(20.5 / 20 / std::sqrt(2.0)), 0.006);
  EXPECT_NEAR(within_2 / double(n), std::erf(40.5 / 20 / std::sqrt(2.0)), 0.003);
  // The table itself: symmetric, unit variance.
  double table_sum = 0, table_sq = 0;
  for (uint64_t i = 0; i < 4096; ++i) {
    const double x = DepthNoiseModel::UnitNormal(i << 52);
    table_sum += x;
    table_sq += x * x;
  }
  EXPECT_NEAR(table_sum, 0, 1e-3);
  EXPECT_NEAR(table_sq / 4096, 1.0, 1e-5);
  std::printf(
      "counter-based depth noise: mean %.3f mm, sd %.3f mm (model %.3f), dropouts %.4f, "
      "within 1/2 sigma %.4f/%.4f\n",
      1e3 * mean, 1e3 * sd, 1e3 * sigma, dropped / double(w * h), within_1 / double(n),
      within_2 / double(n));
}

}  // namespace
}  // namespace aurora::camera
