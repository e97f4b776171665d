#include "eval/episode_runner.h"

#include <algorithm>
#include <fstream>

#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "common/bus/channels.h"
#include "common/bus/clock.h"
#include "common/bus/service_host.h"
#include "common/sim/sim_scene.h"
#include "services/camera/camera_service.h"
#include "services/fusion/fusion_service.h"
#include "services/hand/hand_service.h"
#include "services/planner/planner_service.h"
#include "services/tracker/tracker_service.h"

namespace aurora::eval {

using bus::ServiceHost;

std::vector<Eigen::Vector3f> Points(const aurora::point_cloud_t& cloud) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(cloud.p_m.size());
  for (const auto& p : cloud.p_m) out.emplace_back(p[0], p[1], p[2]);
  return out;
}

mesh::TriangleMesh Mesh(const aurora::mesh_t& m) {
  mesh::TriangleMesh out;
  for (const auto& v : m.vertex_m) out.vertices.emplace_back(v[0], v[1], v[2]);
  for (const auto& t : m.triangle) out.triangles.emplace_back(t[0], t[1], t[2]);
  return out;
}

EpisodeRecord RunInProcess(const EpisodeSpec& spec, double wall_limit_s) {
  const std::string& dir = spec.config_dir;
  const std::string scene_path = spec.work_dir + "/sim_scene.pbtxt";
  // A mesh path is the caller's (relative to the working directory), not the scene file's.
  std::string object = spec.object;
  const std::vector<std::string> known = mesh::KnownObjectNames();
  if (std::find(known.begin(), known.end(), object) == known.end() && !object.empty() &&
      object[0] != '/') {
    char cwd[4096];
    if (getcwd(cwd, sizeof(cwd)) != nullptr) object = std::string(cwd) + "/" + object;
  }
  {
    std::ofstream scene(scene_path);
    scene << "# proto-message: aurora.config.SimSceneOptions\nobject: \"" << object
          << "\"\nobject_size_m: " << spec.object_size_m << "\nseed: " << spec.seed << "\n";
    if (!scene) throw config::ConfigError(scene_path + ": cannot write the episode's scene file");
  }
  EpisodeRecord r;
  r.truth = sim::LoadSimScene(scene_path).object;  // refuses a bad object before anything runs

  auto hand_options = config::LoadConfig<config::HandOptions>(dir + "/hand_lockstep.pbtxt");
  hand_options.set_sim_scene_file(scene_path);
  auto camera_options = config::LoadConfig<config::CameraOptions>(dir + "/camera_lockstep.pbtxt");
  camera_options.mutable_sim()->set_sim_scene_file(scene_path);
  auto planner_options = config::LoadConfig<config::PlannerOptions>(dir + "/planner.pbtxt");
  planner_options.set_strategy(spec.planner);
  planner_options.set_budget_s(spec.budget_s);
  planner_options.set_seed(spec.seed);  // the randomised strategies follow the episode seed
  const std::string in_dir = dir + "/episode.pbtxt";  // resolves the configs' relative paths

  const double t0 = bus::MonotonicSeconds();
  lcm::LCM lcm("memq://");
  bus::EventLoop loop(&lcm);
  ServiceHost<hand::HandService, config::HandOptions> hand(&lcm, &loop, "hand", in_dir, hand_options);
  ServiceHost<camera::CameraService, config::CameraOptions> camera(&lcm, &loop, "camera", in_dir, camera_options);
  ServiceHost<tracker::TrackerService, config::TrackerOptions> tracker(&lcm, &loop, "tracker", dir + "/tracker.pbtxt");
  ServiceHost<fusion::FusionService, config::FusionOptions> fusion(&lcm, &loop, "fusion", dir + "/fusion.pbtxt");
  ServiceHost<planner::PlannerService, config::PlannerOptions> plan(&lcm, &loop, "planner", in_dir, planner_options);

  bus::Bus probe(&lcm, bus::BusOptions{"runner", 5, 1000});
  bool have_mesh = false;
  int64_t start_utime = -1;
  std::vector<double> tracker_ms;
  probe.Subscribe<aurora::hand_state_t>(channels::kHandState, [&](const aurora::hand_state_t& s) {
    if (start_utime < 0) start_utime = s.utime;
    // The cloud as it stood at each whole second of rig time.
    while (static_cast<double>(r.cloud_at_second.size()) <= (s.utime - start_utime) * 1e-6 &&
           r.cloud_at_second.size() <= static_cast<size_t>(spec.budget_s)) {
      r.cloud_at_second.push_back(Points(r.cloud));
    }
  });
  probe.Subscribe<aurora::object_pose_t>(channels::kObjectPose, [&](const aurora::object_pose_t& p) {
    tracker_ms.push_back(p.processing_ms);
  });
  probe.Subscribe<aurora::point_cloud_t>(channels::kFusedCloud, [&](const aurora::point_cloud_t& c) { r.cloud = c; });
  probe.Subscribe<aurora::plan_record_t>(channels::kPlan, [&](const aurora::plan_record_t& p) {
    r.plans.push_back(p);
    r.plan_t_s.push_back(start_utime < 0 ? 0.0 : std::max(0.0, (p.utime - start_utime) * 1e-6));
  });
  probe.Subscribe<aurora::mesh_t>(channels::kMesh, [&](const aurora::mesh_t& m) {
    r.mesh = m;
    have_mesh = true;
  });
  r.finished = loop.RunUntil([&] { return have_mesh; }, wall_limit_s);
  r.wall_s = bus::MonotonicSeconds() - t0;
  r.frames_published = camera.status.CounterValue("frames_published");
  r.frames_tracked = tracker.status.CounterValue("frames_received");
  r.frames_missing = tracker.status.CounterValue("frames_missing");
  r.keyframes = tracker.status.CounterValue("keyframes");
  r.fusion_ms_last = fusion.status.CounterValue("last_integrate_us") / 1e3;
  if (!tracker_ms.empty()) {
    std::nth_element(tracker_ms.begin(), tracker_ms.begin() + tracker_ms.size() / 2, tracker_ms.end());
    r.tracker_ms_median = tracker_ms[tracker_ms.size() / 2];
  }
  return r;
}

}  // namespace aurora::eval
