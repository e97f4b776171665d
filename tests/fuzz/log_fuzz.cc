// libFuzzer target: a recorded log as the log readers see it (LCM's event log format, then the
// strict decoder for the type each channel carries).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "aurora/episode_control_t.hpp"
#include "aurora/hand_state_t.hpp"
#include "aurora/mesh_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "aurora/plan_record_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "aurora/rgbd_frame_t.hpp"
#include "aurora/service_status_t.hpp"
#include "common/bus/bus.h"
#include "common/bus/channels.h"

namespace {

template <class M>
void Decode(const lcm::LogEvent& e) {
  M m;
  aurora::bus::DecodeMessage(e.data, e.datalen, &m);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > (1 << 20)) return 0;
  const std::string path = "/tmp/aurora_log_fuzz_" + std::to_string(getpid()) + ".lcmlog";
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  {
    lcm::LogFile log(path, "r");
    int events = 0;
    while (log.good() && events < 10000) {
      const lcm::LogEvent* e = log.readNextEvent();
      if (e == nullptr) break;
      ++events;
      namespace ch = aurora::channels;
      if (e->channel == ch::kHandState)
        Decode<aurora::hand_state_t>(*e);
      else if (e->channel == ch::kObjectPose)
        Decode<aurora::object_pose_t>(*e);
      else if (e->channel == ch::kFusedCloud)
        Decode<aurora::point_cloud_t>(*e);
      else if (e->channel == ch::kPlan)
        Decode<aurora::plan_record_t>(*e);
      else if (e->channel == ch::kMesh)
        Decode<aurora::mesh_t>(*e);
      else if (e->channel == ch::kEpisode)
        Decode<aurora::episode_control_t>(*e);
      else if (e->channel == ch::kStatus)
        Decode<aurora::service_status_t>(*e);
      else if (e->channel == ch::kRgbd)
        Decode<aurora::rgbd_frame_t>(*e);
    }
  }
  std::remove(path.c_str());
  return 0;
}
