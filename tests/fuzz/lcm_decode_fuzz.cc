// libFuzzer target: every lcm type through the strict decoder every subscription uses
// (bus::DecodeMessage), and the images a decoded message carries through the wire decoders.
// The first byte picks the type; the rest is the message after its fingerprint (which is
// prepended here), so the fuzzer spends its time on the bodies.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "aurora/camera_intrinsics_t.hpp"
#include "aurora/cloud_request_t.hpp"
#include "aurora/episode_control_t.hpp"
#include "aurora/hand_command_t.hpp"
#include "aurora/hand_state_t.hpp"
#include "aurora/image_t.hpp"
#include "aurora/keyframe_request_t.hpp"
#include "aurora/keyframe_t.hpp"
#include "aurora/mesh_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "aurora/plan_record_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "aurora/pose_t.hpp"
#include "aurora/rgbd_frame_t.hpp"
#include "aurora/service_status_t.hpp"
#include "common/bus/bus.h"
#include "common/wire/image_wire.h"

namespace {

void Images(const aurora::image_t& img) {
  try {
    switch (img.pixel_format) {
      case aurora::image_t::PIXEL_FORMAT_RGB8:
        aurora::wire::DecodeRgb(img);
        break;
      case aurora::image_t::PIXEL_FORMAT_DEPTH_U16_MM:
        aurora::wire::DecodeDepth(img);
        break;
      default:
        aurora::wire::DecodeMask(img);
    }
  } catch (const aurora::image::ImageError&) {
    // the expected outcome for garbage
  }
}

void Also(const aurora::rgbd_frame_t& m) {
  Images(m.color);
  Images(m.depth);
  Images(m.mask_true);
}
void Also(const aurora::keyframe_t& m) {
  Images(m.depth);
  Images(m.color);
}
void Also(const aurora::image_t& m) { Images(m); }
template <class M>
void Also(const M&) {}

template <class M>
void Decode(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(8 + size);
  const int64_t hash = M::getHash();
  for (int i = 0; i < 8; ++i)
    bytes[i] = static_cast<uint8_t>(static_cast<uint64_t>(hash) >> (56 - 8 * i));
  if (size > 0) std::memcpy(bytes.data() + 8, data, size);
  M msg;
  if (aurora::bus::DecodeMessage(bytes.data(), static_cast<int>(bytes.size()), &msg).empty())
    Also(msg);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > (1 << 22)) return 0;
  const uint8_t which = data[0];
  ++data;
  --size;
  switch (which % 16) {
    case 0:
      Decode<aurora::pose_t>(data, size);
      break;
    case 1:
      Decode<aurora::camera_intrinsics_t>(data, size);
      break;
    case 2:
      Decode<aurora::image_t>(data, size);
      break;
    case 3:
      Decode<aurora::rgbd_frame_t>(data, size);
      break;
    case 4:
      Decode<aurora::object_pose_t>(data, size);
      break;
    case 5:
      Decode<aurora::keyframe_t>(data, size);
      break;
    case 6:
      Decode<aurora::point_cloud_t>(data, size);
      break;
    case 7:
      Decode<aurora::mesh_t>(data, size);
      break;
    case 8:
      Decode<aurora::plan_record_t>(data, size);
      break;
    case 9:
      Decode<aurora::hand_command_t>(data, size);
      break;
    case 10:
      Decode<aurora::hand_state_t>(data, size);
      break;
    case 11:
      Decode<aurora::episode_control_t>(data, size);
      break;
    case 12:
      Decode<aurora::service_status_t>(data, size);
      break;
    case 13:
      Decode<aurora::keyframe_request_t>(data, size);
      break;
    case 14:
      Decode<aurora::cloud_request_t>(data, size);
      break;
    default:
      Decode<aurora::image_t>(data, size);
      break;
  }
  return 0;
}
