// aurora bench planner: one Ray-GPIS planning update, from P_t to the command (KD-tree and
// 1-NN spacing, rays and anchors, GP fit and receptive-field variance, novelty and u*, the
// action mapping), N = 1024 directions, |P_t| about 20k points sampled on the visible part of
// an object. Median of 25 runs with the production GP (LOCAL) against the exact dense GP
// measured in the same run, and whether they pick the same NBV on every object.
// Target (issue 5): median <= 25 ms on one core.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "bench/bench_json.h"
#include "common/config/config_loader.h"
#include "common/config/rig_calibration.h"
#include "common/geometry/angles.h"
#include "common/mesh/object_library.h"
#include "common/mesh/surface_sampling.h"
#include "common/sim/hand_model.h"
#include "services/planner/core/nbv_to_action.h"
#include "services/planner/core/ray_gpis.h"
#include "services/planner/proto/planner_options.pb.h"
#include "tools/flags.h"

namespace {

using aurora::planner::RayField;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// The points of `object` whose surface faces within ~100 deg of `view_O`: a partial cloud.
std::vector<Eigen::Vector3f> PartialCloud(const std::string& object, const Eigen::Vector3d& view_O,
                                          int samples) {
  std::vector<Eigen::Vector3f> normals;
  const auto all =
      aurora::mesh::SampleSurface(aurora::mesh::MakeObject(object).mesh, samples, 7, &normals);
  std::vector<Eigen::Vector3f> seen;
  for (size_t i = 0; i < all.size(); ++i) {
    if (normals[i].cast<double>().dot(view_O) > -0.2) seen.push_back(all[i]);
  }
  return seen;
}

struct Run {
  RayField field;
  size_t action = 0;
  double mapping_ms = 0, total_ms = 0, cpu_ms = 0;
};

// This thread's CPU time: unlike the wall clock, not inflated when other jobs share the cores.
double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

Run Plan(const aurora::planner::RayGpis& planner, const std::vector<Eigen::Vector3f>& cloud,
         const Eigen::Isometry3d& X_WO, const Eigen::Isometry3d& X_WC) {
  Run r;
  const double cpu0 = ThreadCpuMs();
  const auto t0 = std::chrono::steady_clock::now();
  r.field = planner.Compute(cloud);
  const auto t1 = std::chrono::steady_clock::now();
  const auto m = aurora::planner::MapNbvToAction(r.field.u[static_cast<size_t>(r.field.best)],
                                                 r.field.c, X_WO, X_WC, 1e-6);
  const auto t2 = std::chrono::steady_clock::now();
  r.action = m.best;
  r.mapping_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  r.total_ms = std::chrono::duration<double, std::milli>(t2 - t0).count();
  r.cpu_ms = ThreadCpuMs() - cpu0;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  bool production_only = false;
  CLI::App app{
      "Ray-GPIS planning step on partial clouds: timings, the dense reference and their "
      "agreement.",
      "aurora-bench-planner"};
  app.add_flag("--production-only", production_only,
               "skip the dense reference and the agreement (for profiling)");
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;
  const std::string dir = AURORA_CONFIG_DIR_FOR_BENCH;
  const auto rig = aurora::config::LoadRig(dir + "/rig_calibration.pbtxt");
  const auto options =
      aurora::config::LoadConfig<aurora::config::PlannerOptions>(dir + "/planner.pbtxt");
  aurora::config::RayGpisOptions local_options = options.ray_gpis();
  local_options.mutable_gp()->set_solver(aurora::config::GpOptions::LOCAL);
  aurora::config::RayGpisOptions dense_options = local_options;
  dense_options.mutable_gp()->set_solver(aurora::config::GpOptions::DENSE);
  const aurora::planner::RayGpis local(local_options), dense(dense_options);

  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  X_WO.translation() = Eigen::Vector3d(0, 0, 0.05);
  // The cloud: what a camera along the rig's viewing direction saw of the pepper.
  const Eigen::Vector3d view_W = (rig.X_WC.translation() - X_WO.translation()).normalized();
  const auto cloud = PartialCloud("pepper", X_WO.linear().transpose() * view_W, 32000);

  constexpr int kRuns = 25;
  const int kDenseRuns = production_only ? 0 : 3;
  std::vector<double> total, cpu, index, rays, gp, scoring, mapping, dense_total, dense_gp;
  Run last;
  for (int i = 0; i < kRuns; ++i) {
    last = Plan(local, cloud, X_WO, rig.X_WC);
    total.push_back(last.total_ms);
    cpu.push_back(last.cpu_ms);
    index.push_back(last.field.index_ms);
    rays.push_back(last.field.rays_ms);
    gp.push_back(last.field.gp_ms);
    scoring.push_back(last.field.scoring_ms);
    mapping.push_back(last.mapping_ms);
  }
  Run ref = last;
  for (int i = 0; i < kDenseRuns; ++i) {
    ref = Plan(dense, cloud, X_WO, rig.X_WC);
    dense_total.push_back(ref.total_ms);
    dense_gp.push_back(ref.field.gp_ms);
  }
  const RayField& f = last.field;
  std::printf(
      "planner: one Ray-GPIS update, N = %zu directions, |P_t| = %zu points (pepper, "
      "partial), one core\n",
      f.u.size(), cloud.size());
  std::printf("  hits %d, misses %d (interpolated %d), GP on %d anchors, local_anchors %d\n",
              f.num_hits, f.num_misses, f.num_interpolated, f.num_hits,
              local_options.gp().local_anchors());
  std::printf("  median of %d runs: total %.2f ms wall, %.2f ms thread CPU (target <= 25 ms)\n",
              kRuns, Median(total), Median(cpu));
  std::printf(
      "    KD-tree + 1-NN spacing %.2f ms, rays + anchors %.2f ms, GP + receptive "
      "fields %.2f ms, novelty + u* %.2f ms, action mapping %.3f ms\n",
      Median(index), Median(rays), Median(gp), Median(scoring), Median(mapping));
  std::printf("  dense reference (median of %d): total %.1f ms, GP %.1f ms: %.1fx slower\n",
              kDenseRuns, Median(dense_total), Median(dense_gp),
              Median(dense_total) / Median(total));
  std::printf("  same NBV as dense: %s, same action: %s\n", f.best == ref.field.best ? "yes" : "no",
              last.action == ref.action ? "yes" : "no");

  // NBV agreement over the six objects, each seen from three sides.
  // Same NBV: the same direction, or one the dense GP scores equally (to 1e-6: a tie).
  int steps = 0, same_nbv = 0, tied_nbv = 0, same_action = 0;
  for (const std::string& name : aurora::mesh::KnownObjectNames()) {
    if (production_only) break;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d view_O =
          Eigen::AngleAxisd(2.1 * k, Eigen::Vector3d(0.3, 1, 0.2).normalized()) *
          Eigen::Vector3d(1, 0, 0.3).normalized();
      const auto c = PartialCloud(name, view_O, 32000);
      const Run a = Plan(local, c, X_WO, rig.X_WC), b = Plan(dense, c, X_WO, rig.X_WC);
      ++steps;
      same_nbv += a.field.best == b.field.best;
      const auto ia = static_cast<size_t>(a.field.best), ib = static_cast<size_t>(b.field.best);
      tied_nbv +=
          a.field.best != b.field.best && b.field.Score(ia) >= (1 - 1e-6) * b.field.Score(ib);
      if (a.field.best != b.field.best) {
        std::printf(
            "    %s view %d: NBVs %.1f deg apart; dense U eta %.4g at its u*, %.4g at the "
            "local u*\n",
            name.c_str(), k,
            aurora::geometry::RadToDeg(std::acos(std::min(1.0, a.field.u[ia].dot(b.field.u[ib])))),
            b.field.Score(ib), b.field.Score(ia));
      }
      same_action += a.action == b.action;
    }
  }
  std::printf(
      "  over %d partial views of the six objects: same NBV %d (and %d exact ties in the "
      "dense score), same action %d\n",
      steps, same_nbv, tied_nbv, same_action);
  aurora::bench::PrintJsonLine(
      {{"bench", "planner"},
       {"num_directions", f.u.size()},
       {"cloud_points", cloud.size()},
       {"hits", f.num_hits},
       {"median_ms", aurora::bench::Round(Median(total), 3)},
       {"median_cpu_ms", aurora::bench::Round(Median(cpu), 3)},
       {"index_ms", aurora::bench::Round(Median(index), 3)},
       {"rays_ms", aurora::bench::Round(Median(rays), 3)},
       {"gp_ms", aurora::bench::Round(Median(gp), 3)},
       {"scoring_ms", aurora::bench::Round(Median(scoring), 3)},
       {"mapping_ms", aurora::bench::Round(Median(mapping), 4)},
       {"dense_median_ms", aurora::bench::Round(Median(dense_total), 1)},
       {"dense_ratio", aurora::bench::Round(Median(dense_total) / Median(total), 2)},
       {"target_ms", 25},
       {"agreement_steps", steps},
       {"same_nbv", same_nbv},
       {"tied_nbv", tied_nbv},
       {"same_action", same_action}});
  return 0;
}
