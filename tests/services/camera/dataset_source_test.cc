#include "services/camera/core/dataset_source.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "common/config/config_loader.h"
#include "common/image/png.h"
#include "common/testing/service_fixture.h"
#include "common/wire/image_wire.h"
#include "services/camera/camera_service.h"

namespace aurora::camera {
namespace {

using ::testing::HasSubstr;

// A YCBInEOAT-style sequence written by the test: 3 frames of 32x24.
class DatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/aurora_dataset_XXXXXX";
    dir_ = mkdtemp(tmpl);
    for (const char* sub : {"rgb", "depth", "masks"}) mkdir((dir_ + "/" + sub).c_str(), 0755);
    WriteK("320.5 0 15.5\n0 321 11.5\n0 0 1\n");
    for (int i = 0; i < 3; ++i) WriteFrame(i, 32, 24);
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }

  void WriteK(const std::string& text) { std::ofstream(dir_ + "/cam_K.txt") << text; }
  std::string Name(int i) const {
    char b[32];
    std::snprintf(b, sizeof(b), "%07d.png", i);
    return b;
  }
  void WriteFrame(int i, int w, int h) {
    image::Rgb8 c{
        w, h, std::vector<uint8_t>(static_cast<size_t>(w) * h * 3, static_cast<uint8_t>(10 * i))};
    image::Depth16 d{
        w, h, std::vector<uint16_t>(static_cast<size_t>(w) * h, static_cast<uint16_t>(500 + i))};
    image::Mask8 m{w, h, std::vector<uint8_t>(static_cast<size_t>(w) * h, 0)};
    m.data[5] = 255;
    image::WritePngRgb(dir_ + "/rgb/" + Name(i), c);
    image::WritePngDepth(dir_ + "/depth/" + Name(i), d);
    image::WritePngMask(dir_ + "/masks/" + Name(i), m);
  }
  std::string ErrorOf() {
    try {
      DatasetSource s(dir_, config::DatasetOptions());
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  }

  std::string dir_;
};

TEST_F(DatasetTest, PlaysTheFramesWithTheirIntrinsicsAndMasks) {
  DatasetSource dut(dir_, config::DatasetOptions());
  EXPECT_EQ(dut.size(), 3);
  EXPECT_DOUBLE_EQ(dut.camera().fx_px, 320.5);
  EXPECT_DOUBLE_EQ(dut.camera().cy_px, 11.5);
  EXPECT_EQ(dut.camera().width_px, 32);
  CameraFrame f;
  ASSERT_TRUE(dut.Next(2, std::nullopt, 0, &f));
  EXPECT_EQ(f.depth.data[0], 502);
  EXPECT_EQ(f.color.data[0], 20);
  ASSERT_TRUE(f.mask.has_value());
  EXPECT_EQ(f.mask->data[5], 255);
  EXPECT_EQ(f.mask->data[6], 0);
  EXPECT_FALSE(f.X_CO.has_value());
  EXPECT_FALSE(dut.Next(3, std::nullopt, 0, &f));  // the end
}

TEST_F(DatasetTest, MissingDepthFileIsNamed) {
  unlink((dir_ + "/depth/" + Name(1)).c_str());
  EXPECT_THAT(ErrorOf(), HasSubstr("3 colour but 2 depth images"));
}

TEST_F(DatasetTest, MismatchedNamesAreNamed) {
  rename((dir_ + "/depth/" + Name(1)).c_str(), (dir_ + "/depth/0000009.png").c_str());
  EXPECT_THAT(ErrorOf(), HasSubstr("rgb/0000001.png but depth/0000002.png"));
}

TEST_F(DatasetTest, BadCamKIsRefused) {
  WriteK("320 0 15\n0 321 11\n");
  EXPECT_THAT(ErrorOf(), HasSubstr("cam_K.txt: 6 numbers, a 3x3 intrinsics matrix has 9"));
  WriteK("320 0 15\n0 x 11\n0 0 1\n");
  EXPECT_THAT(ErrorOf(), HasSubstr("'x' is not a number"));
}

TEST_F(DatasetTest, MissingFolderAndLayoutAreNamed) {
  EXPECT_THAT(
      [] {
        try {
          DatasetSource s("/nonexistent/seq", config::DatasetOptions());
        } catch (const config::ConfigError& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      HasSubstr("/nonexistent/seq: dataset folder does not exist"));
  std::system(("rm -rf " + dir_ + "/depth").c_str());
  EXPECT_THAT(ErrorOf(), HasSubstr("no depth/ folder"));
}

TEST_F(DatasetTest, ColourAndDepthOfDifferentSizesAreRefused) {
  image::Depth16 d{16, 24, std::vector<uint16_t>(16 * 24, 1)};
  image::WritePngDepth(dir_ + "/depth/" + Name(0), d);
  EXPECT_THAT(ErrorOf(), HasSubstr("is 32x24 but depth/0000000.png is 16x24"));
}

TEST_F(DatasetTest, AnEightBitDepthImageIsRefused) {
  image::Mask8 m{32, 24, std::vector<uint8_t>(32 * 24, 1)};
  image::WritePngMask(dir_ + "/depth/" + Name(0), m);
  EXPECT_THAT(ErrorOf(), HasSubstr("must be 16-bit single-channel"));
}

class DatasetCameraTest : public testing::ServiceFixture<CameraService, config::CameraOptions> {};

TEST_F(DatasetCameraTest, ACorruptFrameMidSequenceIsReportedAndSkipped) {
  char tmpl[] = "/tmp/aurora_dataset_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  for (const char* sub : {"rgb", "depth"}) mkdir((dir + "/" + sub).c_str(), 0755);
  std::ofstream(dir + "/cam_K.txt") << "50 0 8\n0 50 6\n0 0 1\n";
  for (int i = 0; i < 3; ++i) {
    image::WritePngRgb(dir + "/rgb/" + std::to_string(i) + ".png",
                       image::Rgb8{16, 12, std::vector<uint8_t>(16 * 12 * 3, 1)});
    image::WritePngDepth(dir + "/depth/" + std::to_string(i) + ".png",
                         image::Depth16{16, 12, std::vector<uint16_t>(16 * 12, 700)});
  }
  std::ofstream(dir + "/depth/1.png") << "not a png";  // corrupt after the start-up check
  auto frames = Capture<aurora::rgbd_frame_t>(channels::kRgbd);
  Start(
      "rig_calibration_file: \"rig_calibration.pbtxt\"\nsource: DATASET\nframe_rate_hz: 100\n"
      "dataset { folder: \"" +
      dir + "\" }\n");
  ASSERT_TRUE(SpinUntil([&] { return frames->size() >= 2; }));
  Spin(0.1);
  ASSERT_EQ(frames->size(), 2u);
  EXPECT_EQ((*frames)[0].seq, 0);
  EXPECT_EQ((*frames)[1].seq, 2);
  EXPECT_EQ((*frames)[1].source, aurora::rgbd_frame_t::SOURCE_DATASET);
  EXPECT_EQ((*frames)[1].color_intrinsics.fx_px, 50.0);
  EXPECT_EQ(wire::DecodeDepth((*frames)[1].depth).data[0], 700);
  EXPECT_EQ(status_->CounterValue("source_errors"), 1);
  std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace aurora::camera
