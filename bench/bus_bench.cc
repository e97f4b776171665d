// aurora bench bus: the cost of moving an RGB-D frame over the bus in one process —
// render (test pattern), convert to the wire struct, memq publish + dispatch + decode — at
// 640x576, first with glibc's default allocator settings (the reference), then with
// KeepLargeBuffersInHeap() as every service uses it.
#include <algorithm>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <vector>

#include "bench/bench_json.h"
#include "common/bus/allocator_tuning.h"
#include "common/bus/bus.h"
#include "common/bus/event_loop.h"
#include "common/clock/clock.h"
#include "common/config/rig_calibration.h"
#include "services/camera/camera_service.h"
#include "services/camera/core/test_pattern_source.h"
#include "tools/flags.h"

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct Figures {
  double render_ms = 0, to_wire_ms = 0, transfer_ms = 0;
  double total_ms() const { return render_ms + to_wire_ms + transfer_ms; }
  int bytes = 0;
  int64_t received = 0;
};

Figures Measure(const aurora::config::Rig& rig, int frames) {
  using aurora::clock::MonotonicSeconds;
  aurora::camera::TestPatternSource source(rig.camera);
  lcm::LCM lcm("memq://");
  aurora::bus::Bus bus(&lcm, aurora::bus::BusOptions{"bench", 5, 1000});
  aurora::bus::EventLoop loop(&lcm);
  Figures f;
  bus.Subscribe<aurora::rgbd_frame_t>("BENCH", [&](const aurora::rgbd_frame_t&) { ++f.received; });
  std::vector<double> render, to_wire, transfer;
  for (int i = 0; i < frames; ++i) {
    const double t0 = MonotonicSeconds();
    const aurora::camera::CameraFrame images = source.Render(i);
    const double t1 = MonotonicSeconds();
    const aurora::rgbd_frame_t msg = aurora::camera::ToLcm(
        images, rig.camera_id, aurora::rgbd_frame_t::SOURCE_TEST_PATTERN, i, i, -1, false);
    f.bytes = msg.getEncodedSize();
    const double t2 = MonotonicSeconds();
    bus.Publish("BENCH", msg);
    loop.RunUntil([&] { return f.received == i + 1; }, 5.0);
    const double t3 = MonotonicSeconds();
    render.push_back(1e3 * (t1 - t0));
    to_wire.push_back(1e3 * (t2 - t1));
    transfer.push_back(1e3 * (t3 - t2));
  }
  f.render_ms = Median(render);
  f.to_wire_ms = Median(to_wire);
  f.transfer_ms = Median(transfer);
  return f;
}

void Print(const char* title, const Figures& f) {
  std::printf("%s\n", title);
  std::printf("  render test pattern      %8.3f ms (median)\n", f.render_ms);
  std::printf("  to wire struct           %8.3f ms\n", f.to_wire_ms);
  std::printf("  publish+dispatch+decode  %8.3f ms  (%.0f MB/s)\n", f.transfer_ms,
              f.bytes / 1e6 / (f.transfer_ms / 1e3));
  std::printf("  total                    %8.3f ms  -> %.0f frames/s\n", f.total_ms(),
              1e3 / f.total_ms());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "RGB-D frames over memq://: render, to wire, transfer; glibc defaults against "
      "KeepLargeBuffersInHeap.",
      "aurora-bench-bus"};
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;
  const aurora::config::Rig rig =
      aurora::config::LoadRig(std::string(AURORA_CONFIG_DIR_FOR_BENCH) + "/rig_calibration.pbtxt");
  constexpr int kFrames = 200;
  const Figures reference = Measure(rig, kFrames);
  aurora::bus::KeepLargeBuffersInHeap();
  const Figures tuned = Measure(rig, kFrames);
  std::printf("RGB-D frame 640x576, %.2f MB, %d frames each, one core\n", tuned.bytes / 1e6,
              kFrames);
  Print("glibc defaults (reference):", reference);
  Print("KeepLargeBuffersInHeap (as the services run):", tuned);
  const double speedup = reference.total_ms() / tuned.total_ms();
  std::printf("speed-up %.1fx\n", speedup);
  auto figures = [](const Figures& f) {
    return aurora::bench::Json{{"render_ms", aurora::bench::Round(f.render_ms, 4)},
                               {"to_wire_ms", aurora::bench::Round(f.to_wire_ms, 4)},
                               {"memq_transfer_ms", aurora::bench::Round(f.transfer_ms, 4)},
                               {"frames_per_s", aurora::bench::Round(1e3 / f.total_ms(), 1)}};
  };
  aurora::bench::PrintJsonLine({{"bench", "bus"},
                                {"frame_bytes", tuned.bytes},
                                {"frames", kFrames},
                                {"reference", figures(reference)},
                                {"tuned", figures(tuned)},
                                {"speedup", aurora::bench::Round(speedup, 2)}});
  return reference.received == kFrames && tuned.received == kFrames ? 0 : 1;
}
