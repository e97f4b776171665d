// aurora bench camera: frames per second of the simulated camera at 640x576 on one core —
// ray casting + shading + depth noise (render) and conversion to the wire message (encode:
// raw, or JPEG colour + PNG depth and mask) — for a rotating object with gaiting fingers.
// Target (issue 3): >= 100 frames/s so that lockstep experiments run faster than real time.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "bench/bench_json.h"
#include "common/bus/allocator_tuning.h"
#include "common/clock/clock.h"
#include "common/config/config_loader.h"
#include "common/config/rig_calibration.h"
#include "common/mesh/object_library.h"
#include "common/sim/hand_model.h"
#include "common/sim/sim_scene.h"
#include "services/camera/camera_service.h"
#include "services/camera/core/sim_renderer.h"
#include "services/camera/core/sim_source.h"
#include "services/hand/core/hand_backend.h"
#include "tools/flags.h"

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct Result {
  double render_ms, raw_ms, compressed_ms;
  int raw_bytes, compressed_bytes;
};

Result Measure(const aurora::config::Rig& rig, const std::string& object_name, int frames) {
  using aurora::clock::MonotonicSeconds;
  const aurora::mesh::ObjectModel object = aurora::mesh::MakeObject(object_name);
  const aurora::sim::HandModel hand(aurora::sim::BoundingRadius(object.mesh));
  aurora::config::SimCameraOptions options;
  options.set_sim_scene_file("unused");
  aurora::camera::SimRenderer renderer(rig, object, hand, options);
  aurora::camera::SimFrame f;
  aurora::camera::CameraFrame frame;
  frame.camera = rig.camera;
  std::vector<double> render, raw, compressed;
  Result r{};
  for (int i = 0; i < frames; ++i) {
    const double angle = 0.05 * i;
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    X_WO.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X_WO.translation() = hand.ObjectCenter_W();
    const double t0 = MonotonicSeconds();
    renderer.Render(X_WO, hand.GaitJoints(aurora::sim::Axis::kPosZ, angle), i, &f);
    const double t1 = MonotonicSeconds();
    frame.color = f.color;
    frame.depth = f.depth;
    frame.mask = f.mask;
    frame.X_CO = f.X_CO;
    const auto m_raw = aurora::camera::ToLcm(frame, "k", 1, i, i, i, false);
    const double t2 = MonotonicSeconds();
    const auto m_c = aurora::camera::ToLcm(frame, "k", 1, i, i, i, true);
    const double t3 = MonotonicSeconds();
    render.push_back(1e3 * (t1 - t0));
    raw.push_back(1e3 * (t2 - t1));
    compressed.push_back(1e3 * (t3 - t2));
    r.raw_bytes = m_raw.getEncodedSize();
    r.compressed_bytes = m_c.getEncodedSize();
  }
  r.render_ms = Median(render);
  r.raw_ms = Median(raw);
  r.compressed_ms = Median(compressed);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "The sim camera (640x576) per object: render, raw and compressed frame rates; the sim hand "
      "tick.",
      "aurora-bench-camera"};
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;
  aurora::bus::KeepLargeBuffersInHeap();
  const aurora::config::Rig rig =
      aurora::config::LoadRig(std::string(AURORA_CONFIG_DIR_FOR_BENCH) + "/rig_calibration.pbtxt");
  constexpr int kFrames = 150;
  std::printf("sim camera 640x576, one core, median of %d frames per object\n", kFrames);
  std::printf("%-13s %10s %9s %12s %11s %12s %10s\n", "object", "render ms", "raw ms", "raw fps",
              "compr. ms", "compr. fps", "KB/frame");
  double worst_raw_fps = 1e9, worst_compressed_fps = 1e9, sum_render = 0;
  aurora::bench::Json objects = aurora::bench::Json::object();
  for (const std::string& name : aurora::mesh::KnownObjectNames()) {
    const Result r = Measure(rig, name, kFrames);
    const double raw_fps = 1e3 / (r.render_ms + r.raw_ms);
    const double c_fps = 1e3 / (r.render_ms + r.compressed_ms);
    worst_raw_fps = std::min(worst_raw_fps, raw_fps);
    worst_compressed_fps = std::min(worst_compressed_fps, c_fps);
    sum_render += r.render_ms;
    std::printf("%-13s %10.3f %9.3f %12.0f %11.3f %12.0f %10.0f\n", name.c_str(), r.render_ms,
                r.raw_ms, raw_fps, r.compressed_ms, c_fps, r.compressed_bytes / 1e3);
    objects[name] = {{"render_ms", aurora::bench::Round(r.render_ms, 4)},
                     {"raw_fps", aurora::bench::Round(raw_fps, 1)},
                     {"compressed_fps", aurora::bench::Round(c_fps, 1)},
                     {"compressed_bytes", r.compressed_bytes}};
  }
  std::printf("worst object: %.0f frames/s raw, %.0f frames/s compressed (target >= 100)\n",
              worst_raw_fps, worst_compressed_fps);
  // The sim hand's control tick (motion with slip, gait, 16 tactile channels) while rotating.
  const std::string hand_config = std::string(AURORA_CONFIG_DIR_FOR_BENCH) + "/hand.pbtxt";
  const auto hand_options = aurora::config::LoadConfig<aurora::config::HandOptions>(hand_config);
  auto backend = aurora::hand::MakeHandBackend(hand_options, hand_config);
  const double dt = 1.0 / hand_options.control_rate_hz();
  constexpr int kTicks = 3000;
  backend->StartSegment(aurora::sim::Axis::kPosZ, kTicks * dt + 1);
  const double t0 = aurora::clock::MonotonicSeconds();
  for (int i = 0; i < kTicks; ++i) backend->Step(dt);
  const double tick_us = 1e6 * (aurora::clock::MonotonicSeconds() - t0) / kTicks;
  std::printf("sim hand: %.1f us per control tick -> %.0f ticks/s (rig rate %.0f Hz)\n", tick_us,
              1e6 / tick_us, hand_options.control_rate_hz());
  aurora::bench::PrintJsonLine(
      {{"bench", "camera"},
       {"width", 640},
       {"height", 576},
       {"objects", objects},
       {"min_raw_fps", aurora::bench::Round(worst_raw_fps, 1)},
       {"min_compressed_fps", aurora::bench::Round(worst_compressed_fps, 1)},
       {"target_fps", 100},
       {"hand_tick_us", aurora::bench::Round(tick_us, 2)},
       {"hand_ticks_per_s", aurora::bench::Round(1e6 / tick_us, 0)}});
  return 0;
}
