// aurora bench fusion: integrating one keyframe into the fused cloud (back-projection, PCL
// voxel grid + statistical outlier removal, voxel-map merge) and producing the cloud
// message, for keyframes of the sim camera looking at an object turning in the hand.
// Target (issue 4): <= 10 ms per keyframe.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "bench/bench_json.h"
#include "common/bus/allocator_tuning.h"
#include "common/clock/clock.h"
#include "common/config/config_loader.h"
#include "common/config/rig_calibration.h"
#include "common/geometry/angles.h"
#include "common/mesh/object_library.h"
#include "common/sim/hand_model.h"
#include "common/sim/sim_scene.h"
#include "services/camera/core/sim_renderer.h"
#include "services/fusion/core/fusion.h"
#include "services/fusion/fusion_service.h"
#include "services/fusion/testing/sim_keyframe.h"
#include "tools/flags.h"

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

int main() {
  using aurora::clock::MonotonicSeconds;
  aurora::bus::KeepLargeBuffersInHeap();
  const std::string dir = AURORA_CONFIG_DIR_FOR_BENCH;
  const aurora::config::Rig rig = aurora::config::LoadRig(dir + "/rig_calibration.pbtxt");
  const auto options =
      aurora::config::LoadConfig<aurora::config::FusionOptions>(dir + "/fusion.pbtxt");
  constexpr int kKeyframes = 60;  // 10 degrees apart: a bit more than a 30 s episode gives
  std::printf("fusion per keyframe (voxel %.1f mm), %d keyframes per object, one core\n",
              1e3 * options.voxel_size_m(), kKeyframes);
  std::printf("%-13s %12s %12s %12s %10s\n", "object", "integrate ms", "to wire ms", "max ms",
              "points");
  double worst_median = 0;
  aurora::bench::Json objects = aurora::bench::Json::object();
  for (const std::string& name : aurora::mesh::KnownObjectNames()) {
    const aurora::mesh::ObjectModel object = aurora::mesh::MakeObject(name);
    const aurora::sim::HandModel hand(aurora::sim::BoundingRadius(object.mesh));
    aurora::config::SimCameraOptions camera;
    camera.set_sim_scene_file("unused");
    aurora::camera::SimRenderer renderer(rig, object, hand, camera);
    aurora::fusion::Fusion fusion(options);
    std::vector<double> integrate, wire;
    for (int k = 0; k < kKeyframes; ++k) {
      Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
      X_WO.linear() =
          (Eigen::AngleAxisd(aurora::geometry::DegToRad(k * 10.0), Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd((k / 12) * 0.5, Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
      X_WO.translation() = hand.ObjectCenter_W();
      aurora::camera::SimFrame f;
      renderer.Render(X_WO, hand.GaitJoints(aurora::sim::Axis::kPosZ, 0.3 * k), k, &f);
      const aurora::fusion::DepthKeyframe kf = aurora::testing::SimKeyframe(f, rig.camera);
      const double t0 = MonotonicSeconds();
      fusion.Integrate(kf);
      const double t1 = MonotonicSeconds();
      const auto msg = aurora::fusion::ToLcm(fusion.Cloud(), k, k, k + 1, k, k + 1);
      const double t2 = MonotonicSeconds();
      integrate.push_back(1e3 * (t1 - t0));
      wire.push_back(1e3 * (t2 - t1));
    }
    const double m = Median(integrate), w = Median(wire);
    const double mx = *std::max_element(integrate.begin(), integrate.end());
    worst_median = std::max(worst_median, m + w);
    std::printf("%-13s %12.3f %12.3f %12.3f %10zu\n", name.c_str(), m, w, mx, fusion.size());
    objects[name] = {{"integrate_ms", aurora::bench::Round(m, 4)},
                     {"to_wire_ms", aurora::bench::Round(w, 4)},
                     {"max_ms", aurora::bench::Round(mx, 4)},
                     {"points", fusion.size()}};
  }
  std::printf(
      "worst object: %.2f ms per keyframe (median, integrate + cloud message; target <= 10)\n",
      worst_median);
  aurora::bench::PrintJsonLine({{"bench", "fusion"},
                                {"objects", objects},
                                {"worst_median_ms", aurora::bench::Round(worst_median, 4)},
                                {"target_ms", 10}});
  return 0;
}
