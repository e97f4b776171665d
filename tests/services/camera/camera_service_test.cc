#include "services/camera/camera_service.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/testing/service_fixture.h"
#include "common/wire/pose_wire.h"

namespace aurora::camera {
namespace {

class CameraServiceTest : public testing::ServiceFixture<CameraService, config::CameraOptions> {};

TEST_F(CameraServiceTest, PublishesTheConfiguredNumberOfConsistentFrames) {
  auto frames = Capture<aurora::rgbd_frame_t>(channels::kRgbd);
  Start(
      "rig_calibration_file: \"rig_calibration.pbtxt\"\n"
      "source: TEST_PATTERN\nframe_rate_hz: 100\ncompression: RAW\ntest_pattern { num_frames: 4 "
      "}\n");
  ASSERT_TRUE(SpinUntil([&] { return frames->size() >= 4; }));
  Spin(0.1);  // no fifth frame
  ASSERT_EQ(frames->size(), 4u);
  for (size_t i = 0; i < frames->size(); ++i) {
    const aurora::rgbd_frame_t& f = (*frames)[i];
    EXPECT_EQ(f.seq, static_cast<int64_t>(i));
    EXPECT_EQ(f.color.width_px, 640);
    EXPECT_EQ(f.color.height_px, 576);
    EXPECT_EQ(f.color.size_bytes, 640 * 576 * 3);
    EXPECT_EQ(f.depth.pixel_format, aurora::image_t::PIXEL_FORMAT_DEPTH_U16_MM);
    EXPECT_EQ(f.depth.size_bytes, 640 * 576 * 2);
    EXPECT_EQ(f.color_intrinsics.fx_px, 504.0);
    ASSERT_TRUE(f.has_truth);

    // The truth pose projects to the centroid of the truth mask.
    const Eigen::Isometry3d X_CO = wire::FromLcm(f.X_CO_true);
    const Eigen::Vector3d p = X_CO.translation();
    const double u = 504.0 * p.x() / p.z() + 332.0;
    const double v = 504.0 * p.y() / p.z() + 326.0;
    double su = 0, sv = 0, n = 0;
    for (int r = 0; r < 576; ++r) {
      for (int c = 0; c < 640; ++c) {
        if (f.mask_true.data[static_cast<size_t>(r) * 640 + c]) {
          su += c;
          sv += r;
          ++n;
        }
      }
    }
    ASSERT_GT(n, 1000);
    EXPECT_NEAR(su / n, u, 0.5);
    EXPECT_NEAR(sv / n, v, 0.5);
  }
  EXPECT_EQ(status_->CounterValue("frames_published"), 4);
}

TEST_F(CameraServiceTest, AMissingRigCalibrationFileIsAConfigError) {
  EXPECT_THROW(Start("rig_calibration_file: \"no_such_rig.pbtxt\"\n"
                     "source: TEST_PATTERN\nframe_rate_hz: 30\n"),
               config::ConfigError);
}

}  // namespace
}  // namespace aurora::camera
