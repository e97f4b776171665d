#include "eval/episode_record.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <stdexcept>

#include "aurora/episode_control_t.hpp"
#include "aurora/hand_state_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "aurora/rgbd_frame_t.hpp"
#include "aurora/service_status_t.hpp"
#include "common/bus/bus.h"
#include "common/bus/channels.h"
#include "common/wire/cloud_wire.h"
#include "common/wire/image_wire.h"
#include "common/wire/pose_wire.h"
#include "services/fusion/fusion_service.h"

namespace aurora::eval {
namespace {

template <class Message>
bool Decode(const void* data, int size, Message* out) {
  return bus::DecodeMessage(data, size, out).empty();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

int64_t FileSize(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0 ? static_cast<int64_t>(st.st_size) : -1;
}

// Walks a log event by event; `fn` gets each. @throws LogError.
template <class Fn>
void WalkLog(const std::string& path, Fn&& fn) {
  const int64_t size = FileSize(path);
  if (size < 0) throw LogError(path + ": no such log file");
  lcm::LogFile log(path, "r");
  if (!log.good()) throw LogError(path + ": cannot open the log for reading");
  int64_t events = 0;
  int64_t at = 0;  // the end of the last whole event (a short read leaves the file at its end)
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    fn(*e);
    ++events;
    at = std::ftell(log.getFilePtr());
  }
  if (events == 0) {
    throw LogError(
        path + (size == 0 ? ": the log is empty" : ": not an LCM log (no event could be read)"));
  }
  if (at != size) {
    throw LogError(path + ": corrupt or truncated log: reading stopped after event " +
                   std::to_string(events) + " at byte " + std::to_string(at) + " of " +
                   std::to_string(size));
  }
}

}  // namespace

void EpisodeRecorder::Attach(bus::Bus* bus) {
  bus->Subscribe<aurora::hand_state_t>(
      channels::kHandState, [this](const aurora::hand_state_t& s) { OnHandState(s.utime); });
  bus->Subscribe<aurora::object_pose_t>(channels::kObjectPose,
                                        [this](const aurora::object_pose_t& p) { OnPose(p); });
  bus->Subscribe<aurora::point_cloud_t>(channels::kFusedCloud,
                                        [this](const aurora::point_cloud_t& c) { OnCloud(c); });
  bus->Subscribe<aurora::plan_record_t>(channels::kPlan,
                                        [this](const aurora::plan_record_t& p) { OnPlan(p); });
  bus->Subscribe<aurora::mesh_t>(channels::kMesh, [this](const aurora::mesh_t& m) { OnMesh(m); });
  bus->Subscribe<aurora::keyframe_t>(channels::kKeyframe,
                                     [this](const aurora::keyframe_t& k) { OnKeyframe(k); });
  bus->Subscribe<aurora::episode_control_t>(
      channels::kEpisode, [this](const aurora::episode_control_t& c) {
        if (c.command == aurora::episode_control_t::COMMAND_STOP) OnEpisodeStop(c.budget_s);
      });
  bus->Subscribe<aurora::service_status_t>(
      channels::kStatus, [this](const aurora::service_status_t& s) { OnStatus(s); });
}

void EpisodeRecorder::OnStatus(const aurora::service_status_t& s) {
  if (s.service != "fusion") return;
  // What fusion says about the mesh comes after the STOP (a reason from before it is of an
  // earlier episode of the same fusion).
  // Why fusion answered a STOP with an empty mesh (it says so in its status first).
  if (stop_seen_ && s.last_error.rfind(fusion::kNoMeshStatusPrefix, 0) == 0)
    record_.fusion_no_mesh = s.last_error;
  // Why the mesh came from fusion's fallback (said before that mesh).
  if (stop_seen_ && s.last_error.rfind(fusion::kMeshFallbackStatusPrefix, 0) == 0)
    record_.fusion_mesh_fallback =
        s.last_error.substr(std::string(fusion::kMeshFallbackStatusPrefix).size());
  for (int i = 0; i < s.num_counters; ++i) {
    if (s.counter_name[i] == "last_integrate_us" && s.counter_value[i] > 0)
      OnFusionMs(s.counter_value[i] / 1e3);
  }
}

bool EpisodeRecorder::Feed(const std::string& channel, const void* data, int size) {
  if (channel == channels::kHandState) {
    aurora::hand_state_t s;
    if (!Decode(data, size, &s)) return false;
    OnHandState(s.utime);
  } else if (channel == channels::kRgbd) {
    // Counted without decoding the images: the fingerprint is enough to tell a frame.
    if (size < 8 || bus::ReadFingerprint(data, size) != aurora::rgbd_frame_t::getHash())
      return false;
    OnFrame();
  } else if (channel == channels::kObjectPose) {
    aurora::object_pose_t p;
    if (!Decode(data, size, &p)) return false;
    OnPose(p);
  } else if (channel == channels::kFusedCloud) {
    aurora::point_cloud_t c;
    if (!Decode(data, size, &c)) return false;
    OnCloud(c);
  } else if (channel == channels::kPlan) {
    aurora::plan_record_t p;
    if (!Decode(data, size, &p)) return false;
    OnPlan(p);
  } else if (channel == channels::kMesh) {
    aurora::mesh_t m;
    if (!Decode(data, size, &m)) return false;
    OnMesh(m);
  } else if (channel == channels::kKeyframe) {
    aurora::keyframe_t k;
    if (!Decode(data, size, &k)) return false;
    OnKeyframe(k);
  } else if (channel == channels::kEpisode) {
    aurora::episode_control_t c;
    if (!Decode(data, size, &c)) return false;
    if (c.command == aurora::episode_control_t::COMMAND_STOP) OnEpisodeStop(c.budget_s);
  } else if (channel == channels::kStatus) {
    aurora::service_status_t s;
    if (!Decode(data, size, &s)) return false;
    OnStatus(s);
  }
  return true;
}

void EpisodeRecorder::OnHandState(int64_t utime) {
  if (record_.start_utime < 0) record_.start_utime = utime;
  last_hand_utime_ = std::max(last_hand_utime_, utime);
}

void EpisodeRecorder::OnPose(const aurora::object_pose_t& pose) {
  ++record_.frames_tracked;
  if (pose.is_keyframe) ++record_.keyframes;
  tracker_ms_.push_back(pose.processing_ms);
  TrackedPose t;
  t.utime = pose.utime;
  t.tracked = pose.status == aurora::object_pose_t::STATUS_TRACKING ||
              pose.status == aurora::object_pose_t::STATUS_RECOVERED;
  t.X_CO = wire::FromLcm(pose.X_CO);
  if (pose.has_truth) t.X_CO_true = wire::FromLcm(pose.X_CO_true);
  t.mask_iou_true = pose.mask_iou_true;
  record_.poses.push_back(t);
  record_.pose_source = pose.pose_source;
}

void EpisodeRecorder::OnCloud(const aurora::point_cloud_t& cloud) {
  // A new episode starts fusion's cloud again (seq 0, one keyframe). Any other cloud older than
  // the newest one seen came late (reordered, or asked for again): it adds nothing.
  const bool new_episode = cloud.seq == 0 && cloud.num_keyframes <= 1;
  if (new_episode) {
    clouds_.clear();
    record_.cloud = aurora::point_cloud_t{};
    newest_cloud_seq_ = -1;
  }
  if (!clouds_.empty() && (cloud.seq < newest_cloud_seq_ || cloud.utime < clouds_.back().first))
    return;
  newest_cloud_seq_ = cloud.seq;
  record_.cloud = cloud;
  clouds_.emplace_back(cloud.utime, wire::PointsFromLcm(cloud));
}

void EpisodeRecorder::OnPlan(const aurora::plan_record_t& plan) {
  record_.plans.push_back(plan);
  record_.plan_t_s.push_back(
      record_.start_utime < 0 ? 0.0 : std::max(0.0, (plan.utime - record_.start_utime) * 1e-6));
}

void EpisodeRecorder::OnMesh(const aurora::mesh_t& mesh) {
  record_.mesh = mesh;
  has_mesh_ = true;
}

void EpisodeRecorder::OnKeyframe(const aurora::keyframe_t& msg) {
  if (msg.keyframe_id < 0 || keyframes_.count(msg.keyframe_id) != 0) return;  // a repeat
  try {
    // What fusion integrates of it, with fusion's default pixel rule (the shipped config's).
    keyframes_.emplace(msg.keyframe_id,
                       fusion::CropToUsableDepth(fusion::FromLcm(msg),
                                                 config::FusionOptions().edge_threshold_m()));
  } catch (const image::ImageError&) {
    // Fusion refuses it too; the timeline goes on without it.
  }
}

void EpisodeRecorder::OnEpisodeStop(double budget_s) {
  record_.budget_s = budget_s;
  stop_seen_ = true;
}

EpisodeRecord EpisodeRecorder::Finish() const {
  EpisodeRecord r = record_;
  r.finished = has_mesh_;
  r.frames_missing = std::max<int64_t>(0, r.frames_published - r.frames_tracked);
  r.tracker_ms_median = Median(tracker_ms_);
  r.fusion_ms_median = Median(fusion_ms_);
  double end_s = r.budget_s;
  if (!(end_s > 0) && r.start_utime >= 0) end_s = (last_hand_utime_ - r.start_utime) * 1e-6;
  r.keyframe_data.clear();
  for (const auto& [id, kf] : keyframes_) r.keyframe_data.push_back(kf);
  r.cloud_at_second.clear();
  size_t next = 0;  // clouds_ is in utime order
  const std::vector<Eigen::Vector3f> none;
  const std::vector<Eigen::Vector3f>* current = &none;
  for (int k = 0; r.start_utime >= 0 && k <= static_cast<int>(end_s + 1e-9); ++k) {
    const int64_t at = r.start_utime + static_cast<int64_t>(k) * 1000000;
    while (next < clouds_.size() && clouds_[next].first <= at) current = &clouds_[next++].second;
    r.cloud_at_second.push_back(*current);
  }
  return r;
}

std::vector<LogEvent> ReadLog(const std::string& path) {
  std::vector<LogEvent> events;
  WalkLog(path, [&](const lcm::LogEvent& e) {
    const auto* p = static_cast<const uint8_t*>(e.data);
    events.push_back(LogEvent{e.timestamp, e.channel, std::vector<uint8_t>(p, p + e.datalen)});
  });
  return events;
}

void CheckLog(const std::string& path) {
  WalkLog(path, [](const lcm::LogEvent&) {});
}

EpisodeRecord RecordFromLog(const std::string& path) {
  EpisodeRecorder recorder;
  int64_t bad = 0;
  WalkLog(path, [&](const lcm::LogEvent& e) {
    if (!recorder.Feed(e.channel, e.data, e.datalen)) ++bad;
  });
  if (bad > 0) {
    std::fprintf(stderr, "%s: %lld data-path messages did not decode and were skipped\n",
                 path.c_str(), static_cast<long long>(bad));
  }
  return recorder.Finish();
}

}  // namespace aurora::eval
