#include "services/fusion/fusion_service.h"

#include <algorithm>

#include "aurora/keyframe_request_t.hpp"
#include "common/bus/allocator_tuning.h"
#include "common/bus/channels.h"
#include "common/clock/clock.h"
#include "common/wire/cloud_wire.h"
#include "common/wire/image_wire.h"
#include "common/wire/pose_wire.h"

namespace aurora::fusion {

DepthKeyframe FromLcm(const aurora::keyframe_t& msg) {
  DepthKeyframe kf;
  kf.utime = msg.utime;
  kf.id = msg.keyframe_id;
  kf.X_CO = wire::FromLcm(msg.X_CO);
  const aurora::camera_intrinsics_t& k = msg.depth_intrinsics;
  kf.camera = wire::FromLcm(k);
  image::Depth16 depth = wire::DecodeDepth(msg.depth);
  if (depth.width != k.width_px || depth.height != k.height_px || !(k.fx_px > 0) ||
      !(k.fy_px > 0)) {
    throw image::ImageError("keyframe " + std::to_string(msg.keyframe_id) +
                            ": depth and intrinsics do not match");
  }
  kf.width = depth.width;
  kf.height = depth.height;
  kf.depth_mm = std::move(depth.data);
  if (msg.has_scene_depth) {
    image::Depth16 scene = wire::DecodeDepth(msg.scene_depth);
    if (scene.width != kf.width || scene.height != kf.height) {
      throw image::ImageError("keyframe " + std::to_string(msg.keyframe_id) + ": scene depth " +
                              std::to_string(scene.width) + "x" + std::to_string(scene.height) +
                              " does not match depth " + std::to_string(kf.width) + "x" +
                              std::to_string(kf.height));
    }
    kf.scene_depth_mm = std::move(scene.data);
  }
  if (msg.has_color) {
    // The colour is registered to the depth (the tracker sends it only when the intrinsics
    // are the same); another size is refused like a bad depth image.
    image::Rgb8 color = wire::DecodeRgb(msg.color);
    if (color.width != kf.width || color.height != kf.height) {
      throw image::ImageError("keyframe " + std::to_string(msg.keyframe_id) + ": colour " +
                              std::to_string(color.width) + "x" + std::to_string(color.height) +
                              " does not match depth " + std::to_string(kf.width) + "x" +
                              std::to_string(kf.height));
    }
    kf.rgb = std::move(color.data);
  }
  return kf;
}

aurora::point_cloud_t ToLcm(const std::vector<FusedPoint>& cloud, int64_t utime, int64_t seq,
                            int32_t keyframes, int32_t last_keyframe_id,
                            int32_t keyframes_through) {
  aurora::point_cloud_t msg;
  msg.utime = utime;
  msg.seq = seq;
  msg.frame = aurora::point_cloud_t::FRAME_OBJECT;
  msg.num_keyframes = keyframes;
  msg.last_keyframe_id = last_keyframe_id;
  msg.keyframes_through = keyframes_through;
  msg.num_points = msg.num_view_dirs = static_cast<int32_t>(cloud.size());
  msg.p_m.resize(cloud.size());
  msg.view_dir.resize(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    msg.p_m[i] = {cloud[i].p_O.x(), cloud[i].p_O.y(), cloud[i].p_O.z()};
    msg.view_dir[i] = {cloud[i].view_dir_O.x(), cloud[i].view_dir_O.y(), cloud[i].view_dir_O.z()};
  }
  msg.num_normals = 0;
  const bool color = !cloud.empty() && std::all_of(cloud.begin(), cloud.end(),
                                                   [](const FusedPoint& p) { return p.has_color; });
  msg.num_colors = color ? static_cast<int32_t>(cloud.size()) : 0;
  if (color) {
    msg.rgb.resize(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) {
      msg.rgb[i] = {cloud[i].rgb.x(), cloud[i].rgb.y(), cloud[i].rgb.z()};
    }
  }
  return msg;
}

aurora::mesh_t ToLcm(const MeshResult& result, int64_t utime) {
  aurora::mesh_t msg = wire::ToLcm(result.mesh, utime);
  msg.watertight = result.closed;
  msg.extraction_ms = static_cast<float>(1e3 * result.seconds);
  return msg;
}

FusionService::FusionService(const config::FusionOptions& options,
                             const bus::ServiceContext& context)
    : options_(options),
      context_(context),
      fusion_(options),
      keyframes_received_(context.status->Counter("keyframes_received")),
      keyframes_refused_(context.status->Counter("keyframes_refused")),
      cloud_points_(context.status->Counter("cloud_points")),
      last_integrate_us_(context.status->Counter("last_integrate_us")),
      meshes_(context.status->Counter("meshes")),
      last_mesh_ms_(context.status->Counter("last_mesh_ms")),
      keyframes_duplicate_(context.status->Counter("keyframes_duplicate")),
      keyframes_requested_(context.status->Counter("keyframes_requested")),
      keyframes_through_(context.status->Counter("keyframes_through")),
      clouds_resent_(context.status->Counter("clouds_resent")),
      meshes_resent_(context.status->Counter("meshes_resent")),
      keyframes_of_earlier_episode_(context.status->Counter("keyframes_of_earlier_episode")),
      meshes_empty_(context.status->Counter("meshes_empty")),
      meshes_fallback_(context.status->Counter("meshes_fallback")) {
  context_.bus->Subscribe<aurora::keyframe_t>(
      channels::kKeyframe, [this](const aurora::keyframe_t& kf) { OnKeyframe(kf); });
  context_.bus->Subscribe<aurora::episode_control_t>(
      channels::kEpisode, [this](const aurora::episode_control_t& c) { OnEpisode(c); });
  context_.bus->Subscribe<aurora::object_pose_t>(
      channels::kObjectPose, [this](const aurora::object_pose_t& p) { OnPose(p); });
  context_.bus->Subscribe<aurora::cloud_request_t>(
      channels::kCloudRequest, [this](const aurora::cloud_request_t& r) { OnCloudRequest(r); });
  request_timer_ = context_.loop->AddPeriodic(options_.keyframe_request_period_s(),
                                              [this] { RequestMissing(); });
}

FusionService::~FusionService() { context_.loop->Cancel(request_timer_); }

void FusionService::OnCloudRequest(const aurora::cloud_request_t&) {
  if (fusion_.keyframes() == 0) return;  // nothing to say yet; the planner's wait is bounded
  ++clouds_resent_;
  PublishCloud(last_utime_, last_keyframe_id_);
}

void FusionService::MarkDone(int32_t keyframe_id) {
  integrated_.insert(keyframe_id);
  while (integrated_.count(through_) != 0) ++through_;
  keyframes_through_ = through_;
}

void FusionService::OnPose(const aurora::object_pose_t& pose) {
  if (pose.utime < episode_start_utime_) return;
  announced_ = std::max(announced_, pose.num_keyframes);
}

// Asks for the keyframes that were already missing at the previous tick (one period of grace
// for a keyframe still on its way), at most keyframe_request_max_ids at a time.
void FusionService::RequestMissing() {
  std::set<int32_t> missing;
  for (int32_t id = through_; id < announced_; ++id) {
    if (integrated_.count(id) == 0) missing.insert(id);
  }
  aurora::keyframe_request_t request{};
  request.utime = clock::WallClockUtime();
  request.requester = "fusion";
  for (const int32_t id : missing) {
    if (missing_seen_.count(id) == 0) continue;
    request.keyframe_id.push_back(id);
    if (static_cast<int>(request.keyframe_id.size()) >= options_.keyframe_request_max_ids()) break;
  }
  missing_seen_ = std::move(missing);
  if (request.keyframe_id.empty()) return;
  request.num_ids = static_cast<int32_t>(request.keyframe_id.size());
  keyframes_requested_ += request.num_ids;
  context_.bus->Publish(channels::kKeyframeRequest, request);
}

void FusionService::PublishCloud(int64_t utime, int32_t last_keyframe_id) {
  context_.bus->Publish(
      channels::kFusedCloud,
      ToLcm(fusion_.Cloud(), utime, seq_++, fusion_.keyframes(), last_keyframe_id, through_));
}

void FusionService::OnEpisode(const aurora::episode_control_t& control) {
  if (control.command == aurora::episode_control_t::COMMAND_START) {
    if (!control.episode_id.empty() && control.episode_id == episode_id_) return;  // a repeat
    episode_id_ = control.episode_id;
    episode_start_utime_ = control.utime;
    announced_ = 0;
    last_utime_ = 0;
    last_keyframe_id_ = -1;
    fusion_.Reset();
    seq_ = 0;
    cloud_points_ = 0;
    integrated_.clear();
    through_ = 0;
    keyframes_through_ = 0;
    missing_seen_.clear();
    mesh_.reset();
    mesh_keyframes_ = -1;
    // A reason about the last episode's mesh is not this one's.
    if (mesh_reason_reported_) context_.status->ReportError("");
    mesh_reason_reported_ = false;
    // The last episode's keyframes and mesh are gone: their pages go back to the system, so
    // that RSS follows this episode and not the largest of the session.
    bus::ReturnFreeMemory();
    return;
  }
  if (control.command != aurora::episode_control_t::COMMAND_STOP) return;
  if (mesh_ && mesh_keyframes_ == fusion_.keyframes()) {
    ++meshes_resent_;
    context_.bus->Publish(channels::kMesh, *mesh_);
    return;
  }
  try {
    const MeshResult result =
        ExtractMesh(fusion_.Cloud(), fusion_.kept_keyframes(), options_.meshing());
    last_mesh_ms_ = static_cast<int64_t>(1e3 * result.seconds);
    ++meshes_;
    if (!result.fallback.empty()) {
      ++meshes_fallback_;
      context_.status->ReportError(kMeshFallbackStatusPrefix + result.fallback);
      mesh_reason_reported_ = true;
      context_.status->PublishNow();  // the reason on the bus before the mesh
    }
    mesh_ = ToLcm(result, last_utime_);
    mesh_keyframes_ = fusion_.keyframes();
    context_.bus->Publish(channels::kMesh, *mesh_);
  } catch (const std::invalid_argument& e) {
    context_.status->ReportError(kNoMeshStatusPrefix + std::string(e.what()));
    mesh_reason_reported_ = true;
    // The STOP is still answered, with an empty mesh (the status says why): the planner and
    // a runner waiting for the episode's mesh end the episode instead of waiting for one
    // that cannot come. Repeated STOPs get the same answer.
    ++meshes_empty_;
    context_.status->PublishNow();  // the reason on the bus before the empty mesh
    mesh_ = aurora::mesh_t{};
    mesh_->utime = last_utime_;
    mesh_keyframes_ = fusion_.keyframes();
    context_.bus->Publish(channels::kMesh, *mesh_);
  }
}

void FusionService::OnKeyframe(const aurora::keyframe_t& msg) {
  ++keyframes_received_;
  if (msg.utime < episode_start_utime_) {
    ++keyframes_of_earlier_episode_;  // e.g. resent after the new episode began
    return;
  }
  if (msg.keyframe_id < 0 || integrated_.count(msg.keyframe_id) != 0) {
    ++keyframes_duplicate_;  // a repeat (resent, duplicated on the bus): integrated once
    return;
  }
  DepthKeyframe kf;
  try {
    kf = FromLcm(msg);
  } catch (const image::ImageError& e) {
    ++keyframes_refused_;
    context_.status->ReportError(e.what());
    // Not asked for again (it would come back the same); the planner need not wait for it.
    MarkDone(msg.keyframe_id);
    return;
  }
  const double t0 = clock::MonotonicSeconds();
  fusion_.Integrate(kf);
  last_integrate_us_ = static_cast<int64_t>(1e6 * (clock::MonotonicSeconds() - t0));
  cloud_points_ = static_cast<int64_t>(fusion_.size());
  last_utime_ = std::max(last_utime_, msg.utime);
  MarkDone(kf.id);
  last_keyframe_id_ = kf.id;
  PublishCloud(last_utime_, kf.id);
}

}  // namespace aurora::fusion
