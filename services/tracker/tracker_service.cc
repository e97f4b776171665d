#include "services/tracker/tracker_service.h"

#include <algorithm>

#include "common/bus/channels.h"
#include "common/image/codecs.h"

namespace aurora::tracker {
namespace {

int BytesPerPixel(int8_t format) {
  switch (format) {
    case aurora::image_t::PIXEL_FORMAT_RGB8:
    case aurora::image_t::PIXEL_FORMAT_BGR8:
      return 3;
    case aurora::image_t::PIXEL_FORMAT_GRAY8:
    case aurora::image_t::PIXEL_FORMAT_MASK_U8:
      return 1;
    case aurora::image_t::PIXEL_FORMAT_DEPTH_U16_MM:
      return 2;
    default:
      return 0;
  }
}

std::string CheckImage(const aurora::image_t& img, const char* name) {
  if (img.width_px <= 0 || img.height_px <= 0) return std::string(name) + ": empty image";
  const int bpp = BytesPerPixel(img.pixel_format);
  if (bpp == 0) {
    return std::string(name) + ": unknown pixel format " + std::to_string(img.pixel_format);
  }
  if (img.compression == aurora::image_t::COMPRESSION_NONE &&
      (img.row_stride_bytes < img.width_px * bpp ||
       static_cast<int64_t>(img.size_bytes) !=
           static_cast<int64_t>(img.row_stride_bytes) * img.height_px)) {
    return std::string(name) + ": " + std::to_string(img.size_bytes) + " bytes do not hold " +
           std::to_string(img.width_px) + "x" + std::to_string(img.height_px) + " pixels";
  }
  return "";
}

}  // namespace

std::string CheckFrame(const aurora::rgbd_frame_t& frame) {
  std::string why = CheckImage(frame.color, "color");
  if (why.empty()) why = CheckImage(frame.depth, "depth");
  if (why.empty() && frame.mask_true.width_px > 0) why = CheckImage(frame.mask_true, "mask_true");
  return why;
}

TrackerService::TrackerService(const config::TrackerOptions& options,
                               const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      frames_received_(context.status->Counter("frames_received")),
      frames_missing_(context.status->Counter("frames_missing")),
      frames_out_of_order_(context.status->Counter("frames_out_of_order")),
      source_restarts_(context.status->Counter("source_restarts")),
      frames_invalid_(context.status->Counter("frames_invalid")) {
  context_.bus->Subscribe<aurora::rgbd_frame_t>(
      channels::kRgbd, [this](const aurora::rgbd_frame_t& f) { OnFrame(f); });
}

void TrackerService::OnFrame(const aurora::rgbd_frame_t& frame) {
  sequence_.Observe(frame.seq);
  frames_received_ = sequence_.received();
  frames_missing_ = sequence_.missing();
  frames_out_of_order_ = sequence_.out_of_order();
  source_restarts_ = sequence_.restarts();

  const std::string why = CheckFrame(frame);
  if (!why.empty()) {
    ++frames_invalid_;
    context_.status->ReportError("frame " + std::to_string(frame.seq) + " refused: " + why);
    return;
  }

  aurora::object_pose_t pose{};
  pose.utime = frame.utime;
  pose.frame_seq = frame.seq;
  pose.pose_source = aurora::object_pose_t::POSE_SOURCE_TRUE;
  pose.keyframe_id = -1;
  if (frame.has_truth) {
    pose.X_CO = frame.X_CO_true;
    pose.status = aurora::object_pose_t::STATUS_TRACKING;
    if (frame.mask_true.width_px > 0) {
      const image::Mask8 mask = image::DecodeMask(frame.mask_true);
      pose.visible_area_px = static_cast<int32_t>(
          std::count_if(mask.data.begin(), mask.data.end(), [](uint8_t m) { return m != 0; }));
    }
  } else {
    pose.status = aurora::object_pose_t::STATUS_LOST;
    pose.X_CO.q_AB_wxyz[0] = 1.0;
  }
  context_.bus->Publish(channels::kObjectPose, pose);
}

}  // namespace aurora::tracker
