// The simulated rig in lockstep, in process: hand (the clock), camera and tracker on one
// memq:// bus and one loop, driven by a scripted planner (a command at each segment end).
// Two runs of the same seeded episode give byte-identical camera and hand messages.
#include <gtest/gtest.h>

#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <string>
#include <vector>

#include "aurora/episode_control_t.hpp"
#include "aurora/hand_command_t.hpp"
#include "aurora/hand_state_t.hpp"
#include "aurora/mesh_t.hpp"
#include "aurora/rgbd_frame_t.hpp"
#include "common/bus/bus.h"
#include "common/bus/channels.h"
#include "common/bus/event_loop.h"
#include "common/bus/service_host.h"
#include "common/config/config_loader.h"
#include "common/mesh/object_library.h"
#include "common/mesh/surface_sampling.h"
#include "common/testing/hand_commands.h"
#include "common/testing/service_fixture.h"
#include "eval/metrics.h"
#include "services/camera/camera_service.h"
#include "services/fusion/fusion_service.h"
#include "services/hand/hand_service.h"
#include "services/tracker/tracker_service.h"

namespace aurora {
namespace {

struct Recording {
  std::vector<std::vector<uint8_t>> frames;  // encoded rgbd_frame_t, in order
  std::vector<std::vector<uint8_t>> states;  // encoded hand_state_t with tick >= 0
  std::vector<int64_t> frame_ticks;
  int64_t last_tick = -1;
  int segments_done = 0;
};

// The rig in lockstep on one memq:// bus and one loop: the hand (the clock), the camera and
// the tracker with `tracker_config` (a file of the test configs); the scripted planner's
// schedule, +z, then -x, then -y.
struct LockstepRig {
  explicit LockstepRig(const std::string& tracker_config)
      : hand(&lcm, &loop, "hand", Config("hand_lockstep.pbtxt")),
        camera(&lcm, &loop, "camera", Config("camera_lockstep.pbtxt")),
        tracker(&lcm, &loop, "tracker", Config(tracker_config)) {}
  static std::string Config(const std::string& name) {
    return std::string(AURORA_TEST_CONFIG_DIR) + "/" + name;
  }

  lcm::LCM lcm{"memq://"};
  bus::EventLoop loop{&lcm};
  bus::ServiceHost<hand::HandService, config::HandOptions> hand;
  bus::ServiceHost<camera::CameraService, config::CameraOptions> camera;
  bus::ServiceHost<tracker::TrackerService, config::TrackerOptions> tracker;
  const std::vector<int8_t> schedule = {aurora::hand_command_t::AXIS_POS_Z,
                                        aurora::hand_command_t::AXIS_NEG_X,
                                        aurora::hand_command_t::AXIS_NEG_Y};
};

// One episode: +z, then -x, then -y segments of 1 s each.
Recording RunEpisode() {
  LockstepRig rig("tracker.pbtxt");
  lcm::LCM& lcm = rig.lcm;
  bus::EventLoop& loop = rig.loop;
  const std::vector<int8_t>& schedule = rig.schedule;
  bus::Bus planner(&lcm, bus::BusOptions{"planner", 3600, 1000});
  Recording rec;
  size_t next = 0;
  int64_t seq = 0;
  auto command = [&](int64_t utime) {
    if (next >= schedule.size()) return;
    planner.Publish(channels::kHandCommand,
                    testing::PlannerCommand(utime, ++seq, schedule[next++], 1.0));
  };
  bool waiting_for_segment = false;
  planner.Subscribe<aurora::rgbd_frame_t>(channels::kRgbd, [&](const aurora::rgbd_frame_t& f) {
    rec.frames.push_back(testing::Encode(f));
    rec.frame_ticks.push_back(f.tick);
  });
  planner.Subscribe<aurora::hand_state_t>(channels::kHandState, [&](const aurora::hand_state_t& s) {
    if (s.tick < 0 || s.tick <= rec.last_tick) return;  // repeats while the hand waits
    rec.last_tick = s.tick;
    rec.states.push_back(testing::Encode(s));
    // The planner's part: the first command at the start, the next at each segment's end.
    if (s.tick == 0) {
      command(s.utime);
      waiting_for_segment = true;
    } else if (s.segment_done && waiting_for_segment) {
      ++rec.segments_done;
      command(s.utime);
      waiting_for_segment = next <= schedule.size() && rec.segments_done < 3;
    }
  });
  loop.RunUntil([&] { return rec.segments_done >= 3; }, 60.0);
  EXPECT_EQ(rig.hand.status.CounterValue("lockstep_timeouts"), 0);
  return rec;
}

TEST(LockstepRigTest, TwoRunsOfOneSeededEpisodeGiveByteIdenticalCameraAndHandMessages) {
  const Recording a = RunEpisode();
  const Recording b = RunEpisode();
  ASSERT_EQ(a.segments_done, 3);
  // Three 1 s segments at 30 Hz: about 90 ticks, one frame per tick.
  EXPECT_GE(a.states.size(), 90u);
  EXPECT_LE(a.states.size(), 96u);
  ASSERT_EQ(a.frames.size(), a.states.size());
  for (size_t i = 0; i < a.frame_ticks.size(); ++i)
    ASSERT_EQ(a.frame_ticks[i], static_cast<int64_t>(i));
  ASSERT_EQ(a.frames.size(), b.frames.size());
  ASSERT_EQ(a.states.size(), b.states.size());
  for (size_t i = 0; i < a.frames.size(); ++i) ASSERT_EQ(a.frames[i], b.frames[i]) << "frame " << i;
  for (size_t i = 0; i < a.states.size(); ++i) ASSERT_EQ(a.states[i], b.states[i]) << "state " << i;
  // And the object did move: the first and last frames differ.
  EXPECT_NE(a.frames.front(), a.frames.back());
  std::printf("lockstep: %zu frames and %zu hand states per run, byte-identical\n", a.frames.size(),
              a.states.size());
}

// The loop camera -> tracker -> fusion under the hand's clock with true poses: the fused
// cloud lies on the cube and covers more of it with every segment.
TEST(LockstepRigTest, TheFusedCloudOfTrueKeyframesLiesOnTheObjectAndGrows) {
  LockstepRig rig("tracker_truth.pbtxt");
  lcm::LCM& lcm = rig.lcm;
  bus::EventLoop& loop = rig.loop;
  const std::vector<int8_t>& schedule = rig.schedule;
  bus::ServiceHost<fusion::FusionService, config::FusionOptions> fusion(
      &lcm, &loop, "fusion", LockstepRig::Config("fusion.pbtxt"));
  bus::Bus planner(&lcm, bus::BusOptions{"planner", 3600, 1000});
  size_t next = 0;
  int64_t seq = 0, last_tick = -1;
  std::vector<aurora::point_cloud_t> clouds;
  std::vector<size_t> cloud_size_at_segment_end;
  planner.Subscribe<aurora::point_cloud_t>(
      channels::kFusedCloud, [&](const aurora::point_cloud_t& c) { clouds.push_back(c); });
  planner.Subscribe<aurora::hand_state_t>(channels::kHandState, [&](const aurora::hand_state_t& s) {
    if (s.tick <= last_tick) return;
    last_tick = s.tick;
    if (s.tick != 0 && !s.segment_done) return;
    if (s.tick != 0)
      cloud_size_at_segment_end.push_back(clouds.empty() ? 0 : clouds.back().p_m.size());
    if (next >= schedule.size()) return;
    planner.Publish(channels::kHandCommand,
                    testing::PlannerCommand(s.utime, ++seq, schedule[next++], 3.0));
  });
  loop.RunUntil([&] { return cloud_size_at_segment_end.size() >= 3; }, 120.0);
  ASSERT_EQ(cloud_size_at_segment_end.size(), 3u);
  ASSERT_FALSE(clouds.empty());
  EXPECT_LT(cloud_size_at_segment_end[0], cloud_size_at_segment_end[1]);
  EXPECT_LT(cloud_size_at_segment_end[1], cloud_size_at_segment_end[2]);

  // Precision and recall at 5 mm against the true cube (the object frame is the truth's:
  // true poses), brute force.
  const mesh::ObjectModel cube = mesh::MakeObject("cube");
  const std::vector<Eigen::Vector3f> truth = mesh::SampleSurface(cube.mesh, 4000, 1);
  const aurora::point_cloud_t& c = clouds.back();
  auto nearest = [](const Eigen::Vector3f& q, const auto& points, auto get) {
    double best = 1e9;
    for (const auto& p : points) best = std::min(best, double((get(p) - q).squaredNorm()));
    return std::sqrt(best);
  };
  std::vector<Eigen::Vector3f> cloud;
  for (const auto& p : c.p_m) cloud.emplace_back(p[0], p[1], p[2]);
  int precise = 0, recalled = 0;
  for (const auto& p : cloud) precise += nearest(p, truth, [](const auto& x) { return x; }) < 0.005;
  for (const auto& t : truth)
    recalled += nearest(t, cloud, [](const auto& x) { return x; }) < 0.005;
  const double precision = double(precise) / cloud.size();
  const double recall = double(recalled) / truth.size();
  EXPECT_GT(precision, 0.97);
  EXPECT_GT(recall, 0.6);  // three segments, the palm side hidden: not all of it yet
  // The episode's end: fusion extracts the mesh.
  std::vector<aurora::mesh_t> meshes;
  planner.Subscribe<aurora::mesh_t>(channels::kMesh,
                                    [&](const aurora::mesh_t& m) { meshes.push_back(m); });
  aurora::episode_control_t stop{};
  stop.command = aurora::episode_control_t::COMMAND_STOP;
  planner.Publish(channels::kEpisode, stop);
  ASSERT_TRUE(loop.RunUntil([&] { return !meshes.empty(); }, 30.0));
  const aurora::mesh_t& m = meshes.front();
  EXPECT_EQ(m.utime, c.utime);
  // On this partial scan Open3D's Poisson leaves ~170 boundary edges (cracks); the repair in
  // ExtractMesh (walls of no thickness removed, touching sheets cut apart, loops fanned)
  // closes them.
  EXPECT_TRUE(m.watertight);
  mesh::TriangleMesh recon;
  for (const auto& v : m.vertex_m) recon.vertices.emplace_back(v[0], v[1], v[2]);
  for (const auto& t : m.triangle) recon.triangles.emplace_back(t[0], t[1], t[2]);
  const auto mesh_f = eval::MeshFScores(recon, cube.mesh, 10000, 7);
  const auto pcd_f = eval::FScores(cloud, truth);
  EXPECT_NEAR(pcd_f[1].precision, precision, 0.02);  // the KD-tree agrees with brute force
  EXPECT_GT(mesh_f[2].f, 0.7);  // three 3 s segments: most of the cube, not its palm side
  const mesh::MeshStats stats = mesh::ComputeStats(recon);
  std::printf("lockstep mesh: %d boundary / %d non-manifold edges\n", stats.boundary_edges,
              stats.nonmanifold_edges);
  std::printf(
      "lockstep mesh: %d triangles, closed %d, %.0f ms; Mesh F@2/5/10 %.3f/%.3f/%.3f, "
      "PCD F@2/5/10 %.3f/%.3f/%.3f\n",
      m.num_triangles, m.watertight, m.extraction_ms, mesh_f[0].f, mesh_f[1].f, mesh_f[2].f,
      pcd_f[0].f, pcd_f[1].f, pcd_f[2].f);
  std::printf(
      "lockstep fusion: %zu keyframes, %zu points; at 5 mm precision %.3f recall %.3f "
      "(clouds at segment ends: %zu, %zu, %zu)\n",
      static_cast<size_t>(c.num_keyframes), cloud.size(), precision, recall,
      cloud_size_at_segment_end[0], cloud_size_at_segment_end[1], cloud_size_at_segment_end[2]);
}

}  // namespace
}  // namespace aurora
