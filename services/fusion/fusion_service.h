#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>

#include "aurora/cloud_request_t.hpp"
#include "aurora/episode_control_t.hpp"
#include "aurora/keyframe_t.hpp"
#include "aurora/mesh_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "aurora/point_cloud_t.hpp"
#include "common/bus/service_context.h"
#include "services/fusion/core/fusion.h"
#include "services/fusion/core/mesh_extraction.h"
#include "services/fusion/proto/fusion_options.pb.h"

namespace aurora::fusion {

// How fusion's status begins the reason when it answers a STOP with an empty mesh (the
// episode recorder reads it back into the report).
inline constexpr const char* kNoMeshStatusPrefix = "no mesh at the episode's end: ";
// Fusion's status (last_error) when the episode's mesh came from the fallback (the volume held
// nothing inside: Poisson on the cloud), before that mesh.
inline constexpr const char* kMeshFallbackStatusPrefix = "the episode's mesh is the fallback's: ";

// Wire conversions (pure functions). @throws image::ImageError for a bad depth image.
DepthKeyframe FromLcm(const aurora::keyframe_t& msg);
aurora::point_cloud_t ToLcm(const std::vector<FusedPoint>& cloud, int64_t utime, int64_t seq,
                            int32_t keyframes, int32_t last_keyframe_id, int32_t keyframes_through);
aurora::mesh_t ToLcm(const MeshResult& mesh, int64_t utime);

// The fusion service: integrates each keyframe (AURORA_KEYFRAME) and publishes the fused
// cloud in the object frame on AURORA_FUSED_CLOUD, stamped with the keyframe's utime (the
// planner knows from it that fusion has caught up). An episode START (AURORA_EPISODE) starts
// a new cloud; a STOP extracts the final mesh and publishes it on AURORA_MESH (an empty one,
// with the reason in the status, when the cloud cannot be meshed).
// Each keyframe id is integrated once (repeats are counted and dropped); the cloud says which
// keyframes it holds (keyframes_through: all ids below it). Keyframes the tracker announced on
// its poses (num_keyframes) but that never came are asked for again on
// AURORA_KEYFRAME_REQUEST, so one lost message, a late start or a restart loses nothing.
// Episodes back to back: a START is taken once per episode_id (it is repeated), and keyframes
// and poses older than its utime (the new episode's start) are the previous episode's: dropped.
class FusionService {
 public:
  FusionService(const config::FusionOptions& options, const bus::ServiceContext& context);
  ~FusionService();

  const Fusion& fusion() const { return fusion_; }

 private:
  void OnKeyframe(const aurora::keyframe_t& keyframe);
  void OnEpisode(const aurora::episode_control_t& control);
  void OnPose(const aurora::object_pose_t& pose);
  void RequestMissing();
  // A keyframe id is done (integrated, or refused for good): through_ moves past it.
  void MarkDone(int32_t keyframe_id);
  void OnCloudRequest(const aurora::cloud_request_t& request);
  void PublishCloud(int64_t utime, int32_t last_keyframe_id);

  const config::FusionOptions options_;
  bus::ServiceContext context_;
  Fusion fusion_;
  int64_t seq_ = 0;
  int64_t last_utime_ = 0;
  std::set<int32_t> integrated_;    // keyframe ids in the cloud
  int32_t through_ = 0;             // every id below it is integrated
  int32_t announced_ = 0;           // keyframes the tracker says it has made
  std::set<int32_t> missing_seen_;  // missing at the previous request tick
  bus::EventLoop::TimerId request_timer_ = 0;
  int32_t last_keyframe_id_ = -1;
  std::string episode_id_;                   // of the last START taken
  int64_t episode_start_utime_ = INT64_MIN;  // older keyframes and poses: an earlier episode
  // The episode's mesh, kept so that a repeated STOP (the planner repeats it until it sees a
  // mesh) is answered without meshing again when no keyframe came since.
  std::optional<aurora::mesh_t> mesh_;
  int32_t mesh_keyframes_ = -1;
  int64_t& keyframes_received_;
  int64_t& keyframes_refused_;
  int64_t& cloud_points_;
  int64_t& last_integrate_us_;
  int64_t& meshes_;
  int64_t& last_mesh_ms_;
  int64_t& keyframes_duplicate_;
  int64_t& keyframes_requested_;
  int64_t& keyframes_through_;
  int64_t& clouds_resent_;
  int64_t& meshes_resent_;
  int64_t& keyframes_of_earlier_episode_;
  int64_t& meshes_empty_;     // STOPs answered with an empty mesh: the cloud could not be meshed
  int64_t& meshes_fallback_;  // meshes made by the fallback (MeshResult::fallback)
  // The status's error is about this episode's mesh (no mesh, or the fallback's): cleared at
  // the next episode's START.
  bool mesh_reason_reported_ = false;
};

}  // namespace aurora::fusion
