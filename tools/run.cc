// aurora-run: one episode, written up. Until the multi-process runner lands, --in-process is
// required: every service on one memq:// bus in lockstep, true poses.
//
//   aurora-run --object NAME|PATH [--object-size-m S] [--planner P] [--seed N] [--budget-s 30]
//              [--true-poses] --in-process --out DIR
//
// Writes DIR/report.json, DIR/report.md, DIR/fused.ply, DIR/mesh.ply.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "aurora/hand_command_t.hpp"
#include "common/bus/allocator_tuning.h"
#include "common/config/config_loader.h"
#include "common/mesh/mesh_io.h"
#include "eval/episode_runner.h"
#include "eval/metrics.h"
#include "services/planner/strategy.h"

namespace {

const char* ActionName(int8_t a) {
  switch (a) {
    case aurora::hand_command_t::AXIS_NEG_X: return "-x";
    case aurora::hand_command_t::AXIS_NEG_Y: return "-y";
    case aurora::hand_command_t::AXIS_POS_Z: return "+z";
    default: return "stop";
  }
}

std::string Json(const std::vector<aurora::eval::FScore>& f) {
  char b[128];
  std::snprintf(b, sizeof(b), "{\"2mm\": %.4f, \"5mm\": %.4f, \"10mm\": %.4f}", f[0].f, f[1].f, f[2].f);
  return b;
}

int Usage(const char* why) {
  std::fprintf(stderr,
               "aurora-run: %s\nusage: aurora-run --object NAME|PATH [--object-size-m S] "
               "[--planner P] [--seed N] [--budget-s 30] [--true-poses] --in-process --out DIR\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  aurora::bus::KeepLargeBuffersInHeap();
  aurora::eval::EpisodeSpec spec;
  spec.config_dir = AURORA_CONFIG_DIR_FOR_TOOLS;
  std::string out;
  bool in_process = false;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--object") spec.object = value();
      else if (a == "--object-size-m") spec.object_size_m = std::stod(value());
      else if (a == "--planner") spec.planner = value();
      else if (a == "--seed") spec.seed = std::stoull(value());
      else if (a == "--budget-s") spec.budget_s = std::stod(value());
      else if (a == "--true-poses") {}  // the only pose source built so far
      else if (a == "--in-process") in_process = true;
      else if (a == "--out") out = value();
      else throw std::invalid_argument("unknown argument '" + a + "'");
    }
  } catch (const std::exception& e) {
    return Usage(e.what());
  }
  if (out.empty()) return Usage("--out DIR is required");
  if (!in_process) {
    return Usage("the multi-process episode runner is not built yet: add --in-process");
  }
  if (!(spec.budget_s > 0)) return Usage("--budget-s must be > 0");
  // Refuse what cannot work before anything runs: the planner, the out dir, the object.
  try {
    aurora::planner::MakeStrategy(spec.planner);
  } catch (const std::exception& e) {
    return Usage(e.what());
  }
  mkdir(out.c_str(), 0755);
  if (access(out.c_str(), W_OK) != 0) {
    std::fprintf(stderr, "aurora-run: cannot write to the out dir '%s'\n", out.c_str());
    return 2;
  }
  spec.work_dir = out;
  aurora::eval::EpisodeRecord r;
  try {
    r = aurora::eval::RunInProcess(spec);
  } catch (const aurora::config::ConfigError& e) {
    std::fprintf(stderr, "aurora-run: %s\n", e.what());
    return 2;
  }
  if (!r.finished) {
    std::fprintf(stderr, "aurora-run: the episode did not finish within the wall-clock limit\n");
    return 1;
  }
  const auto points = aurora::eval::Points(r.cloud);
  const auto mesh = aurora::eval::Mesh(r.mesh);
  const auto pcd = aurora::eval::PointCloudFScores(points, r.truth.mesh, 10000, 1);
  const auto mesh_f = aurora::eval::MeshFScores(mesh, r.truth.mesh, 10000, 2);
  std::vector<double> f5;
  std::ostringstream timeline;
  for (size_t k = 0; k < r.cloud_at_second.size(); ++k) {
    const double f = r.cloud_at_second[k].empty()
                         ? 0.0
                         : aurora::eval::PointCloudFScores(r.cloud_at_second[k], r.truth.mesh, 4000, 3)[1].f;
    f5.push_back(f);
    timeline << (k ? ", " : "") << "{\"t_s\": " << k << ", \"f5_pcd\": " << f << ", \"q95\": null}";
  }
  std::ostringstream steps;
  for (size_t i = 0; i < r.plans.size(); ++i) {
    const auto& p = r.plans[i];
    steps << (i ? ", " : "") << "{\"t_s\": " << r.plan_t_s[i] << ", \"action\": \""
          << ActionName(p.chosen_action) << "\", \"scores\": {";
    for (int a = 0; a < p.num_actions; ++a) {
      steps << (a ? ", " : "") << "\"" << ActionName(p.action[a]) << "\": " << p.score[a];
    }
    steps << "}, \"planning_ms\": " << p.total_ms << "}";
  }
  aurora::mesh::SaveMeshPly(out + "/mesh.ply", mesh);
  aurora::mesh::TriangleMesh cloud_only;
  cloud_only.vertices = points;
  aurora::mesh::SaveMeshPly(out + "/fused.ply", cloud_only);
  {
    std::ofstream j(out + "/report.json");
    j << "{\n  \"object\": \"" << spec.object << "\",\n  \"planner\": \"" << spec.planner
      << "\",\n  \"seed\": " << spec.seed << ",\n  \"budget_s\": " << spec.budget_s
      << ",\n  \"pose_source\": \"true\",\n  \"pcd_fscore\": " << Json(pcd)
      << ",\n  \"mesh_fscore\": " << Json(mesh_f) << ",\n  \"mesh_watertight\": "
      << (r.mesh.watertight ? "true" : "false") << ",\n  \"f_auc\": " << aurora::eval::FAuc(f5)
      << ",\n  \"timeline\": [" << timeline.str() << "],\n  \"plan_steps\": [" << steps.str()
      << "],\n  \"timings_ms\": {\"tracker_per_frame\": " << r.tracker_ms_median
      << ", \"fusion_last_keyframe\": " << r.fusion_ms_last << ", \"meshing\": "
      << r.mesh.extraction_ms << "},\n  \"frames\": {\"published\": " << r.frames_published
      << ", \"tracked\": " << r.frames_tracked << ", \"keyframes\": " << r.keyframes
      << ", \"dropped\": " << r.frames_missing << "},\n  \"wall_s\": " << r.wall_s << "\n}\n";
  }
  {
    std::ofstream m(out + "/report.md");
    m << "# Episode: " << spec.object << ", planner " << spec.planner << ", seed " << spec.seed
      << ", " << spec.budget_s << " s, true poses\n\n"
      << "| | F@2 | F@5 | F@10 |\n|---|---|---|---|\n";
    char row[160];
    std::snprintf(row, sizeof(row), "| PCD-PCD | %.3f | %.3f | %.3f |\n| Mesh-Mesh | %.3f | %.3f | %.3f |\n",
                  pcd[0].f, pcd[1].f, pcd[2].f, mesh_f[0].f, mesh_f[1].f, mesh_f[2].f);
    m << row << "\nMesh closed: " << (r.mesh.watertight ? "yes" : "no") << "; F-AUC (PCD F@5) "
      << aurora::eval::FAuc(f5) << "; " << r.keyframes << " keyframes of " << r.frames_published
      << " frames; " << r.wall_s << " s wall.\n\nPlots and renders come with the report issue work.\n";
  }
  std::printf("%s / %s: PCD F@2/5/10 %.3f/%.3f/%.3f, Mesh %.3f/%.3f/%.3f, closed %s, %.1f s wall -> %s\n",
              spec.object.c_str(), spec.planner.c_str(), pcd[0].f, pcd[1].f, pcd[2].f, mesh_f[0].f,
              mesh_f[1].f, mesh_f[2].f, r.mesh.watertight ? "yes" : "no", r.wall_s, out.c_str());
  return 0;
}
