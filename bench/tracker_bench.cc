// aurora bench tracker: the CAD-free tracker per frame at 640x576 on one core, segmentation
// included (the tracker core's Segmentation: the workspace minus the hand model at the
// reported joints, as mask_source SEGMENTATION does), on sim sequences of the project's own
// renderer (depth noise, gaiting fingers): per-frame time, the joint keyframe-pool
// optimisation time, and the rotation / translation errors against the truth after the
// first-frame alignment. Targets (issue 10): median <= 33 ms (aim <= 10 ms); median <= 2 deg
// and 2 mm, max <= 5 deg and 5 mm.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench_json.h"
#include "common/bus/allocator_tuning.h"
#include "common/clock/clock.h"
#include "common/config/config_loader.h"
#include "common/config/rig_calibration.h"
#include "services/hand/core/sim_hand_backend.h"
#include "services/hand/proto/hand_options.pb.h"
#include "services/tracker/core/feature_tracker.h"
#include "services/tracker/core/segmentation.h"
#include "services/tracker/proto/tracker_options.pb.h"
#include "services/tracker/testing/sim_sequence.h"
#include "tools/flags.h"

namespace {

using aurora::bench::Json;
using aurora::bench::Round;
using aurora::tracker::simseq::Quantile;

struct Result {
  std::vector<double> frame_ms, segment_ms, track_ms, pool_ms, inliers, features, iou;
  std::vector<double> join_wait_ms;  // pool_join_frames: the wall time a join waited
  std::vector<double> wall_ms;       // the same as frame_ms on the wall clock
  aurora::tracker::simseq::PoseErrors errors;
  std::vector<double> error_t_s;  // the time of each entry of `errors`
  std::vector<double> lost_t_s;   // the time of each lost frame
  int lost = 0;
  int frames = 0;
  int64_t relocalisations = 0;
  int64_t pool_keyframes = 0;
  int64_t pool_updates_refused = 0;
};

// CPU time of this thread (s): the time on one core even when the machine is shared.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

bool g_verbose = false;
bool g_true_mask = false;
bool g_log_pool = false;
double g_window_s = 0;  // > 0: errors and lost frames per window of this length
// Non-zero: the objects' symmetry axis in their own frame (--symmetry-axis): the errors less
// turns about it are printed beside the plain ones.
Eigen::Vector3d g_symmetry_axis = Eigen::Vector3d::Zero();

// The pool's keyframes (frame index) with each one's rotation / translation error against the
// truth at its frame, after the first-frame alignment: shows which keyframes anchor the
// current frame and whether the pool optimisation moved them off the truth.
void PrintPool(const aurora::tracker::FeatureTracker& tracker,
               const std::vector<Eigen::Isometry3d>& truth, const Eigen::Isometry3d& X_true0,
               const Eigen::Isometry3d& X_est0) {
  std::printf("    pool:");
  for (const auto& k : tracker.pool_keyframes()) {
    aurora::tracker::simseq::PoseErrors e;
    e.Add(X_true0, X_est0, truth[static_cast<size_t>(k.frame)], k.X_CO);
    std::printf(" %lld(%.1f/%.1f)", static_cast<long long>(k.frame), e.rot_deg.back(),
                e.trans_mm.back());
  }
  std::printf("\n");
}

Result RunSequence(const aurora::config::Rig& rig, const aurora::config::TrackerOptions& options,
                   const aurora::tracker::simseq::SimSequenceOptions& so) {
  using aurora::clock::MonotonicSeconds;
  aurora::tracker::simseq::SimSequence seq(rig, so);
  aurora::tracker::Segmentation segmentation(options.segmentation(), rig.camera, rig.X_WC,
                                             &seq.hand());
  aurora::tracker::FeatureTracker tracker(options.feature_tracker());
  aurora::camera::SimFrame f;
  aurora::sim::JointVector q;
  Result r;
  if (g_symmetry_axis.squaredNorm() > 0) r.errors.set_symmetry_axis(g_symmetry_axis);
  Eigen::Isometry3d X_true0, X_est0;
  std::vector<Eigen::Isometry3d> truth;
  double last_rot_deg = 0;
  for (int i = 0; i < seq.frames(); ++i) {
    seq.Next(&f, &q);
    truth.push_back(f.X_CO);
    const double t_s = i / so.frame_rate_hz;
    const double w0 = MonotonicSeconds();
    const double t0 = ThreadCpuSeconds();
    aurora::image::Mask8 removed;
    const aurora::image::Mask8 mask =
        g_true_mask ? f.mask : segmentation.Segment(f.depth, q, nullptr, &removed);
    const double t1 = ThreadCpuSeconds();
    aurora::tracker::TrackerInput in;
    in.color = &f.color;
    in.depth = &f.depth;
    in.mask = &mask;
    in.removed = g_true_mask ? nullptr : &removed;
    in.camera = rig.camera;
    const aurora::tracker::TrackResult t = tracker.Track(in);
    const double t2 = ThreadCpuSeconds();
    r.wall_ms.push_back(1e3 * (MonotonicSeconds() - w0));
    r.segment_ms.push_back(1e3 * (t1 - t0));
    r.track_ms.push_back(1e3 * (t2 - t1));
    r.frame_ms.push_back(1e3 * (t2 - t0));
    r.iou.push_back(aurora::tracker::MaskIoU(mask, f.mask));
    if (t.pool_optimisation_ms > 0) r.pool_ms.push_back(t.pool_optimisation_ms);
    if (t.pool_optimisation_ms > 0 && !t.pool_keyframe_added) {
      r.join_wait_ms.push_back(t.pool_join_wait_ms);
    }
    if (i == 0) {
      X_true0 = f.X_CO;
      X_est0 = t.X_CO;
    }
    if (t.status == aurora::tracker::TrackStatus::kLost) {
      ++r.lost;
      r.lost_t_s.push_back(t_s);
      if (g_log_pool) {
        std::printf("  %6.2f s frame %3d: lost (reason %d, mask %d px, features %d, matches %d)\n",
                    t_s, i, static_cast<int>(t.lost_reason), t.mask_px, t.features, t.matches);
      }
    } else {
      r.errors.Add(X_true0, X_est0, f.X_CO, t.X_CO);
      r.error_t_s.push_back(t_s);
      const double rot = r.errors.rot_deg.back();
      // A step in the error (or a keyframe joining): which keyframes are in the pool now.
      if (g_log_pool && (t.pool_keyframe_added || rot - last_rot_deg > 1.0)) {
        std::printf(
            "  %6.2f s frame %3d: error %.2f deg %.2f mm (was %.2f deg)%s%s inliers %d\n", t_s, i,
            rot, r.errors.trans_mm.back(), last_rot_deg, t.pool_keyframe_added ? " +keyframe" : "",
            t.status == aurora::tracker::TrackStatus::kRecovered ? " recovered" : "", t.inliers);
        PrintPool(tracker, truth, X_true0, X_est0);
      }
      last_rot_deg = rot;
      if (g_verbose) {
        std::printf(
            "  frame %3d: %s features %d matches %d inliers %d residual %.2f mm dense %d "
            "e %.4f%s: error %.2f deg %.2f mm, %.1f ms (features %.1f match %.1f solve %.1f)\n",
            i, t.status == aurora::tracker::TrackStatus::kRecovered ? "recovered" : "tracked",
            t.features, t.matches, t.inliers, 1e3 * t.residual_rms_m, t.dense_residuals,
            t.update_magnitude, t.pool_keyframe_added ? " +keyframe" : "", r.errors.rot_deg.back(),
            r.errors.trans_mm.back(), r.frame_ms.back(), t.features_ms, t.match_ms, t.optimise_ms);
      }
      r.inliers.push_back(t.inliers);
      r.features.push_back(t.features);
    }
  }
  r.frames = seq.frames();
  r.relocalisations = tracker.stats().relocalisations;
  r.pool_keyframes = tracker.stats().pool_keyframes_added;
  r.pool_updates_refused = tracker.stats().pool_updates_refused;
  return r;
}

// Errors and lost frames per time window (step growth over a long episode).
void PrintWindows(const Result& r, double duration_s) {
  for (double w0 = 0; w0 < duration_s - 1e-9; w0 += g_window_s) {
    const double w1 = w0 + g_window_s;
    std::vector<double> rot, trans, sym;
    for (size_t i = 0; i < r.error_t_s.size(); ++i) {
      if (r.error_t_s[i] >= w0 && r.error_t_s[i] < w1) {
        rot.push_back(r.errors.rot_deg[i]);
        trans.push_back(r.errors.trans_mm[i]);
        if (i < r.errors.rot_sym_deg.size()) sym.push_back(r.errors.rot_sym_deg[i]);
      }
    }
    const auto lost = std::count_if(r.lost_t_s.begin(), r.lost_t_s.end(),
                                    [&](double t) { return t >= w0 && t < w1; });
    std::printf(
        "  %4.0f-%-4.0f s: rot med/max %6.2f %6.2f deg, trans med/max %6.2f %6.2f mm, lost %ld", w0,
        w1, Quantile(rot, 0.5), Quantile(rot, 1.0), Quantile(trans, 0.5), Quantile(trans, 1.0),
        static_cast<long>(lost));
    if (!sym.empty()) {
      std::printf("; less symmetry turns med/max %6.2f %6.2f deg", Quantile(sym, 0.5),
                  Quantile(sym, 1.0));
    }
    std::printf("\n");
  }
}

void Print(const std::string& label, const Result& r) {
  std::printf(
      "%-22s %6.2f %6.2f %6.2f %6.2f %7.1f %5.0f %5.0f %4d | %5.2f %5.2f %5.2f | %5.2f %5.2f "
      "%5.2f\n",
      label.c_str(), Quantile(r.frame_ms, 0.5), Quantile(r.frame_ms, 0.95),
      Quantile(r.segment_ms, 0.5), Quantile(r.track_ms, 0.5), Quantile(r.pool_ms, 0.5),
      Quantile(r.features, 0.5), Quantile(r.inliers, 0.5), r.lost, Quantile(r.errors.rot_deg, 0.5),
      Quantile(r.errors.rot_deg, 0.95), Quantile(r.errors.rot_deg, 1.0),
      Quantile(r.errors.trans_mm, 0.5), Quantile(r.errors.trans_mm, 0.95),
      Quantile(r.errors.trans_mm, 1.0));
  if (!r.errors.rot_sym_deg.empty()) {
    std::printf(
        "%-22s less turns about the symmetry axis: rot err med/p95/max %5.2f %5.2f %5.2f deg; "
        "error axis to symmetry axis med %5.1f deg\n",
        "", Quantile(r.errors.rot_sym_deg, 0.5), Quantile(r.errors.rot_sym_deg, 0.95),
        Quantile(r.errors.rot_sym_deg, 1.0), Quantile(r.errors.axis_angle_deg, 0.5));
  }
}

Json Stats(const std::vector<double>& v, int decimals) {
  return Json{{"median", Round(Quantile(v, 0.5), decimals)},
              {"p95", Round(Quantile(v, 0.95), decimals)},
              {"max", Round(Quantile(v, 1.0), decimals)}};
}

}  // namespace

int main(int argc, char** argv) {
  aurora::bus::KeepLargeBuffersInHeap();
  const std::string config_dir = AURORA_CONFIG_DIR_FOR_BENCH;
  std::vector<std::string> objects;
  std::string features = "config";
  bool textureless = false;
  bool so_noise_free = false;
  double seconds_per_axis = 2;
  CLI::App app{
      "The CAD-free tracker per frame (segmentation included) on sim sequences, one core: "
      "time, keyframe-pool optimisation time, errors against the truth.",
      "aurora-bench-tracker"};
  app.add_option("--features", features,
                 "orb, akaze, sift, all (each in turn), or config (tracker_feature.pbtxt's)")
      ->capture_default_str();
  app.add_flag("--textureless", textureless, "uniform albedo instead of the solid texture");
  app.add_option("--seconds-per-axis", seconds_per_axis,
                 "each sequence turns about +z, -x, -y for this long")
      ->check(aurora::tools::Positive())
      ->capture_default_str();
  std::string overrides;
  app.add_option("--set", overrides,
                 "feature_tracker fields in text format over the config's, e.g. 'dense_weight: 0'");
  app.add_flag("--verbose", g_verbose, "every frame's figures");
  app.add_flag("--true-mask", g_true_mask, "the renderer's mask instead of the segmentation");
  app.add_flag("--noise-free", so_noise_free, "no depth noise (diagnostics)");
  bool episode = false;
  app.add_flag("--episode", episode,
               "a 30 s episode as `aurora-run --planner fixed` turns the object: +z,-x,-y,+z,-x, "
               "6 s each, with config/hand_lockstep.pbtxt's wobble, rate jitter, drift and slip; "
               "errors per 10 s window");
  uint64_t seed = 1;
  app.add_option("--seed", seed, "the sequence's seed (noise, slip)")->capture_default_str();
  app.add_flag("--log-pool", g_log_pool,
               "when a keyframe joins or the error steps up by > 1 deg, the pool's keyframes "
               "with their errors; every lost frame");
  app.add_option("--window-s", g_window_s, "errors per window of this length (0: none)")
      ->capture_default_str();
  std::string symmetry_axis;
  app.add_option("--symmetry-axis", symmetry_axis,
                 "x, y or z: the objects' symmetry axis in their own frame (cylinder, pepper: "
                 "z); prints the rotation error less turns about it beside the plain one");
  std::string axes = "+z,-x,-y";
  app.add_option("--axes", axes, "the sequence's rotation axes in turn, each of -x -y +z")
      ->capture_default_str();
  app.add_option("OBJECT", objects,
                 "objects (default: cube pepper): a built-in name or a mesh file, optionally "
                 "@SIZE_M, the largest side it is scaled to (e.g. docs/meshes/torus.obj@0.07)");
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;
  if (objects.empty()) objects = {"cube", "pepper"};
  if (!symmetry_axis.empty()) {
    if (symmetry_axis != "x" && symmetry_axis != "y" && symmetry_axis != "z") {
      std::fprintf(stderr, "aurora-bench-tracker: --symmetry-axis: '%s' is not x, y or z\n",
                   symmetry_axis.c_str());
      return 2;
    }
    g_symmetry_axis = Eigen::Vector3d::Unit(symmetry_axis[0] - 'x');
  }
  if (episode) {
    axes = "+z,-x,-y,+z,-x";
    seconds_per_axis = 6;
    if (g_window_s == 0) g_window_s = 10;
  }
  const aurora::config::Rig rig = aurora::config::LoadRig(config_dir + "/rig_calibration.pbtxt");
  auto options = aurora::config::LoadConfig<aurora::config::TrackerOptions>(
      config_dir + "/tracker_feature.pbtxt");
  if (!overrides.empty()) {
    aurora::config::FeatureTrackerOptions extra;
    aurora::config::ParseConfigText(overrides, "--set", &extra);
    options.mutable_feature_tracker()->MergeFrom(extra);
  }
  using FT = aurora::config::FeatureTrackerOptions;
  std::vector<std::pair<std::string, FT::FeatureType>> types;
  if (features == "all") {
    types = {{"orb", FT::ORB}, {"akaze", FT::AKAZE}, {"sift", FT::SIFT}};
  } else if (features == "orb") {
    types = {{"orb", FT::ORB}};
  } else if (features == "akaze") {
    types = {{"akaze", FT::AKAZE}};
  } else if (features == "sift") {
    types = {{"sift", FT::SIFT}};
  } else if (features == "config") {
    const FT::FeatureType t = options.feature_tracker().feature_type();
    types = {{FT::FeatureType_Name(t), t}};
  } else {
    std::fprintf(stderr, "aurora-bench-tracker: --features: unknown '%s'\n", features.c_str());
    return 2;
  }
  aurora::tracker::simseq::SimSequenceOptions so;
  so.segments.clear();
  {
    const std::vector<std::pair<std::string, aurora::sim::Axis>> names = {
        {"-x", aurora::sim::Axis::kNegX},
        {"-y", aurora::sim::Axis::kNegY},
        {"+z", aurora::sim::Axis::kPosZ}};
    size_t start = 0;
    while (start <= axes.size()) {
      const size_t end = std::min(axes.find(',', start), axes.size());
      const std::string a = axes.substr(start, end - start);
      const auto it =
          std::find_if(names.begin(), names.end(), [&](const auto& n) { return n.first == a; });
      if (it == names.end()) {
        std::fprintf(stderr, "aurora-bench-tracker: --axes: unknown axis '%s' (use -x -y +z)\n",
                     a.c_str());
        return 2;
      }
      so.segments.push_back({it->second, seconds_per_axis});
      start = end + 1;
    }
  }
  so.seed = seed;
  if (episode) {
    const auto hand = aurora::config::LoadConfig<aurora::config::HandOptions>(
        config_dir + "/hand_lockstep.pbtxt");
    const aurora::config::SimHandOptions& sim = hand.sim();
    so.gait_period_s = sim.gait_period_s();
    so.motion = aurora::hand::ToObjectMotionOptions(sim, seed);
  }
  so.uniform_albedo = textureless;
  so.noise_free = so_noise_free;
  std::printf(
      "CAD-free tracker, 640x576, one core, segmentation included, %s objects, 30 deg/s about "
      "%s (%.1f s each); times are this thread's CPU time (wall-clock figures in the JSON)\n",
      textureless ? "textureless" : "textured", axes.c_str(), seconds_per_axis);
  std::printf("%-22s %6s %6s %6s %6s %7s %5s %5s %4s | %-17s | %-17s\n", "object/features",
              "med ms", "p95 ms", "seg", "track", "kf opt", "feat", "inl", "lost",
              "rot err med/p95/max deg", "trans med/p95/max mm");
  Result all;  // every object of the last feature type
  std::string last_type;
  Json per = Json::object();
  for (const auto& [name, type] : types) {
    options.mutable_feature_tracker()->set_feature_type(type);
    all = Result{};
    last_type = name;
    for (const std::string& object : objects) {
      const size_t at = object.rfind('@');
      so.object = object.substr(0, at);
      so.object_size_m = 0;
      if (at != std::string::npos) {
        try {
          so.object_size_m = std::stod(object.substr(at + 1));
        } catch (const std::exception&) {
          so.object_size_m = -1;
        }
        if (!(so.object_size_m > 0)) {
          std::fprintf(stderr, "aurora-bench-tracker: %s: the size after @ must be metres > 0\n",
                       object.c_str());
          return 2;
        }
      }
      const Result r = RunSequence(rig, options, so);
      const std::string label = std::filesystem::path(so.object).stem().string();
      Print(label + "/" + name, r);
      if (g_window_s > 0) PrintWindows(r, r.frames / so.frame_rate_hz);
      per[name][label] = {{"median_ms", Round(Quantile(r.frame_ms, 0.5), 2)},
                          {"inliers_median", Quantile(r.inliers, 0.5)},
                          {"lost_frames", r.lost},
                          {"rot_err_deg", Stats(r.errors.rot_deg, 2)},
                          {"trans_err_mm", Stats(r.errors.trans_mm, 2)}};
      auto append = [](std::vector<double>* a, const std::vector<double>& b) {
        a->insert(a->end(), b.begin(), b.end());
      };
      append(&all.frame_ms, r.frame_ms);
      append(&all.wall_ms, r.wall_ms);
      append(&all.segment_ms, r.segment_ms);
      append(&all.track_ms, r.track_ms);
      append(&all.pool_ms, r.pool_ms);
      append(&all.join_wait_ms, r.join_wait_ms);
      append(&all.inliers, r.inliers);
      append(&all.features, r.features);
      append(&all.iou, r.iou);
      append(&all.errors.rot_deg, r.errors.rot_deg);
      append(&all.errors.trans_mm, r.errors.trans_mm);
      all.lost += r.lost;
      all.frames += r.frames;
      all.relocalisations += r.relocalisations;
      all.pool_keyframes += r.pool_keyframes;
      all.pool_updates_refused += r.pool_updates_refused;
    }
  }
  std::printf("mask IoU against the truth (segmentation): median %.3f\n", Quantile(all.iou, 0.5));
  aurora::bench::PrintJsonLine(
      Json{{"bench", "tracker"},
           {"features", last_type},
           {"textureless", textureless},
           {"frames", all.frames},
           {"median_ms", Round(Quantile(all.frame_ms, 0.5), 2)},
           {"p95_ms", Round(Quantile(all.frame_ms, 0.95), 2)},
           {"median_wall_ms", Round(Quantile(all.wall_ms, 0.5), 2)},
           {"p95_wall_ms", Round(Quantile(all.wall_ms, 0.95), 2)},
           {"segmentation_ms", Round(Quantile(all.segment_ms, 0.5), 2)},
           {"track_ms", Round(Quantile(all.track_ms, 0.5), 2)},
           {"keyframe_opt_ms", Round(Quantile(all.pool_ms, 0.5), 2)},
           {"keyframe_opt_max_ms", Round(Quantile(all.pool_ms, 1.0), 2)},
           {"pool_join_wait_max_ms", Round(Quantile(all.join_wait_ms, 1.0), 2)},
           {"rot_err_deg", Stats(all.errors.rot_deg, 2)},
           {"trans_err_mm", Stats(all.errors.trans_mm, 2)},
           {"lost_frames", all.lost},
           {"relocalisations", all.relocalisations},
           {"pool_keyframes_added", all.pool_keyframes},
           {"pool_updates_refused", all.pool_updates_refused},
           {"mask_iou_median", Round(Quantile(all.iou, 0.5), 3)},
           {"per_object", per}});
  return 0;
}
