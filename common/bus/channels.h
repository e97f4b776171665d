#pragma once

#include "common/wire/wire_only.h"

// Every LCM channel of the system, in one place (DESIGN.md §2).
namespace aurora::channels {

inline constexpr const char* kRgbd = "AURORA_RGBD";               // rgbd_frame_t
inline constexpr const char* kObjectPose = "AURORA_OBJECT_POSE";  // object_pose_t
inline constexpr const char* kKeyframe = "AURORA_KEYFRAME";       // keyframe_t
// keyframe_request_t: fusion asks the tracker to send keyframes again (lost or missed).
inline constexpr const char* kKeyframeRequest = "AURORA_KEYFRAME_REQUEST";
inline constexpr const char* kFusedCloud = "AURORA_FUSED_CLOUD";  // point_cloud_t
// cloud_request_t: the planner asks fusion for its cloud again (the last one may be lost).
inline constexpr const char* kCloudRequest = "AURORA_CLOUD_REQUEST";
inline constexpr const char* kMesh = "AURORA_MESH";             // mesh_t
inline constexpr const char* kPlan = "AURORA_PLAN";             // plan_record_t
inline constexpr const char* kHandCommand = "AURORA_HAND_CMD";  // hand_command_t
inline constexpr const char* kHandState = "AURORA_HAND_STATE";  // hand_state_t
inline constexpr const char* kEpisode = "AURORA_EPISODE";       // episode_control_t
inline constexpr const char* kStatus = "AURORA_STATUS";         // service_status_t

}  // namespace aurora::channels
