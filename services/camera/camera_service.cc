#include "services/camera/camera_service.h"

#include <cstring>

#include "common/bus/channels.h"
#include "common/bus/clock.h"
#include "common/config/config_loader.h"
#include "common/geometry/pose.h"

namespace aurora::camera {
namespace {

aurora::image_t RawImage(int width, int height, int8_t format, int bytes_per_pixel,
                         const void* data, int64_t utime) {
  aurora::image_t img;
  img.utime = utime;
  img.width_px = width;
  img.height_px = height;
  img.row_stride_bytes = width * bytes_per_pixel;
  img.pixel_format = format;
  img.compression = aurora::image_t::COMPRESSION_NONE;
  img.size_bytes = img.row_stride_bytes * height;
  img.data.resize(static_cast<size_t>(img.size_bytes));
  std::memcpy(img.data.data(), data, img.data.size());  // depth: host is little-endian
  return img;
}

}  // namespace

void ToLcm(const config::CameraModel& camera, int64_t utime, aurora::camera_intrinsics_t* msg) {
  msg->utime = utime;
  msg->width_px = camera.width_px;
  msg->height_px = camera.height_px;
  msg->fx_px = camera.fx_px;
  msg->fy_px = camera.fy_px;
  msg->cx_px = camera.cx_px;
  msg->cy_px = camera.cy_px;
  msg->distortion_model = camera.distortion.empty()
                              ? aurora::camera_intrinsics_t::DISTORTION_NONE
                              : aurora::camera_intrinsics_t::DISTORTION_BROWN_CONRADY;
  msg->num_distortion = static_cast<int8_t>(camera.distortion.size());
  msg->distortion = camera.distortion;
}

aurora::rgbd_frame_t ToLcm(const RgbdImages& images, const config::Rig& rig, int64_t utime,
                           int64_t seq) {
  aurora::rgbd_frame_t msg;
  msg.utime = utime;
  msg.seq = seq;
  msg.camera_id = rig.camera_id;
  msg.source = aurora::rgbd_frame_t::SOURCE_TEST_PATTERN;
  ToLcm(rig.camera, utime, &msg.color_intrinsics);
  msg.depth_intrinsics = msg.color_intrinsics;
  const int w = images.width_px, h = images.height_px;
  msg.color = RawImage(w, h, aurora::image_t::PIXEL_FORMAT_RGB8, 3, images.rgb.data(), utime);
  msg.depth = RawImage(w, h, aurora::image_t::PIXEL_FORMAT_DEPTH_U16_MM, 2,
                       images.depth_mm.data(), utime);
  msg.has_truth = true;
  geometry::ToLcm(images.X_CO, utime, &msg.X_CO_true);
  msg.mask_true = RawImage(w, h, aurora::image_t::PIXEL_FORMAT_MASK_U8, 1, images.mask.data(),
                           utime);
  msg.tick = -1;
  return msg;
}

CameraService::CameraService(const config::CameraOptions& options,
                             const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      rig_(config::LoadRig(
          config::ResolveConfigPath(context.config_path, options.rig_calibration_file()))),
      frames_counter_(context.status->Counter("frames_published")) {
  source_ = std::make_unique<TestPatternSource>(rig_.camera);
  timer_ = context_.loop->AddPeriodic(1.0 / options_.frame_rate_hz(), [this] { PublishFrame(); });
}

CameraService::~CameraService() { context_.loop->Cancel(timer_); }

void CameraService::PublishFrame() {
  const int64_t limit = options_.test_pattern().num_frames();
  if (limit > 0 && next_seq_ >= limit) {
    context_.loop->Cancel(timer_);
    return;
  }
  const int64_t utime = bus::WallClockUtime();
  const aurora::rgbd_frame_t msg = ToLcm(source_->Render(next_seq_), rig_, utime, next_seq_);
  if (context_.bus->Publish(channels::kRgbd, msg)) ++frames_counter_;
  ++next_seq_;
}

}  // namespace aurora::camera
