#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "aurora/hand_command_t.hpp"
#include "common/mesh/mesh_io.h"
#include "eval/mesh_render.h"
#include "eval/plot.h"

namespace aurora::eval {
namespace {

const char* FallbackName(int8_t fallback) {
  switch (fallback) {
    case aurora::plan_record_t::FALLBACK_NONE:
      return "none";
    case aurora::plan_record_t::FALLBACK_POSE_TIMEOUT:
      return "pose_timeout";
    case aurora::plan_record_t::FALLBACK_FUSION_TIMEOUT:
      return "fusion_timeout";
  }
  return "unknown";
}

std::string Json(const std::vector<FScore>& f) {
  char b[128];
  std::snprintf(b, sizeof(b), "{\"2mm\": %.4f, \"5mm\": %.4f, \"10mm\": %.4f}", f[0].f, f[1].f, f[2].f);
  return b;
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof(b), "%.6g", v);
  return b;
}

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

const char* ActionName(int8_t a) {
  switch (a) {
    case aurora::hand_command_t::AXIS_NEG_X: return "-x";
    case aurora::hand_command_t::AXIS_NEG_Y: return "-y";
    case aurora::hand_command_t::AXIS_POS_Z: return "+z";
    default: return "stop";
  }
}

EpisodeScores Score(const EpisodeRecord& r) {
  EpisodeScores s;
  s.pcd = PointCloudFScores(Points(r.cloud), r.truth.mesh, 10000, 1);
  s.mesh = MeshFScores(Mesh(r.mesh), r.truth.mesh, 10000, 2);
  size_t plan = 0;
  double q95 = std::numeric_limits<double>::quiet_NaN();
  for (size_t k = 0; k < r.cloud_at_second.size(); ++k) {
    s.f5_at_second.push_back(r.cloud_at_second[k].empty()
                                 ? 0.0
                                 : PointCloudFScores(r.cloud_at_second[k], r.truth.mesh, 4000, 3)[1].f);
    while (plan < r.plans.size() && r.plan_t_s[plan] <= static_cast<double>(k) + 1e-9) {
      if (r.plans[plan].num_directions > 0) q95 = r.plans[plan].u_q95;
      ++plan;
    }
    s.q95_at_second.push_back(q95);
  }
  s.f_auc = FAuc(s.f5_at_second);
  return s;
}

void WriteReport(const std::string& dir, const ReportInfo& info, const EpisodeRecord& r,
                 const EpisodeScores& s) {
  // Figures: F@5 and q95 of U over rig time with the replanning instants; the mesh beside
  // the ground truth.
  std::vector<double> t_s;
  for (size_t k = 0; k < s.f5_at_second.size(); ++k) t_s.push_back(static_cast<double>(k));
  std::vector<double> replans;  // the first plan is at 0 s: the start, not a replanning
  for (double t : r.plan_t_s) {
    if (t > 0) replans.push_back(t);
  }
  PlotSpec spec;
  spec.title = "PCD F@5 over time (" + info.object + ", " + info.planner + ")";
  spec.x_label = "rig time [s]";
  spec.y_label = "F@5";
  spec.x_range = AxisRange{0, std::max(1.0, info.budget_s)};
  spec.y_range = AxisRange{0, 1};
  spec.vlines = replans;
  WriteLinePlotPng(dir + "/f5.png", spec, {{"PCD F@5", t_s, s.f5_at_second, kPlotBlue}});
  bool have_q95 = false;
  for (double q : s.q95_at_second) have_q95 |= std::isfinite(q);
  spec.title = "q95 of U over time (" + info.planner + ")";
  spec.y_label = "q95(U)";
  spec.y_range.reset();
  WriteLinePlotPng(dir + "/q95.png", spec, {{"q95(U)", t_s, s.q95_at_second, kPlotRed}});
  WriteMeshComparisonPng(dir + "/mesh.png", Mesh(r.mesh), r.truth.mesh);
  mesh::SaveMeshPly(dir + "/mesh.ply", Mesh(r.mesh));
  mesh::TriangleMesh cloud_only;
  cloud_only.vertices = Points(r.cloud);
  mesh::SaveMeshPly(dir + "/fused.ply", cloud_only);

  std::ostringstream timeline;
  for (size_t k = 0; k < s.f5_at_second.size(); ++k) {
    timeline << (k ? ",\n    " : "") << "{\"t_s\": " << k << ", \"f5_pcd\": " << Num(s.f5_at_second[k])
             << ", \"q95\": " << Num(s.q95_at_second[k]) << "}";
  }
  std::ostringstream steps;
  for (size_t i = 0; i < r.plans.size(); ++i) {
    const auto& p = r.plans[i];
    steps << (i ? ",\n    " : "") << "{\"t_s\": " << Num(r.plan_t_s[i]) << ", \"action\": \""
          << ActionName(p.chosen_action) << "\", \"scores\": {";
    for (int a = 0; a < p.num_actions; ++a) {
      steps << (a ? ", " : "") << "\"" << ActionName(p.action[a]) << "\": " << Num(p.score[a]);
    }
    steps << "}, \"planning_ms\": " << Num(p.total_ms) << ", \"cloud_points\": " << p.cloud_points;
    steps << ", \"keyframes_wanted\": " << p.keyframes_wanted << ", \"keyframes_used\": "
          << p.keyframes_used << ", \"fallback\": \"" << FallbackName(p.fallback) << "\"";
    if (p.num_directions > 0) {
      steps << ", \"q95\": " << Num(p.u_q95) << ", \"hits\": " << p.num_hits << ", \"misses\": " << p.num_misses
            << ", \"interpolated\": " << p.num_interpolated;
    }
    for (const StepRollout& ro : r.rollouts) {
      if (ro.step != p.step) continue;
      steps << ", \"actual_f5_gain\": {\"-x\": " << Num(ro.f5_gain[0]) << ", \"-y\": " << Num(ro.f5_gain[1])
            << ", \"+z\": " << Num(ro.f5_gain[2]) << "}, \"actual_coverage_gain\": {\"-x\": "
            << Num(ro.coverage_gain[0]) << ", \"-y\": " << Num(ro.coverage_gain[1]) << ", \"+z\": "
            << Num(ro.coverage_gain[2]) << "}, \"corr\": " << Num(ro.corr) << ", \"regret\": " << Num(ro.regret);
    }
    steps << "}";
  }
  // Corr.: the mean over steps where it is defined (the scores or the gains not all equal).
  double corr_sum = 0, regret_sum = 0;
  int corr_n = 0;
  for (const StepRollout& ro : r.rollouts) {
    if (std::isfinite(ro.corr)) {
      corr_sum += ro.corr;
      ++corr_n;
    }
    regret_sum += ro.regret;
  }
  std::vector<double> planning;
  for (const auto& p : r.plans) planning.push_back(p.total_ms);
  std::sort(planning.begin(), planning.end());
  const double planning_median = planning.empty() ? std::numeric_limits<double>::quiet_NaN()
                                                  : planning[planning.size() / 2];
  const double corr_mean = corr_n > 0 ? corr_sum / corr_n : std::numeric_limits<double>::quiet_NaN();
  {
    const std::string path = dir + "/report.json";
    std::ofstream j(path);
    j << "{\n  \"object\": " << Quote(info.object) << ",\n  \"planner\": " << Quote(info.planner)
      << ",\n  \"seed\": " << info.seed << ",\n  \"budget_s\": " << Num(info.budget_s)
      << ",\n  \"mode\": " << Quote(info.mode) << ",\n  \"pose_source\": " << Quote(info.pose_source)
      << ",\n  \"pcd_fscore\": " << Json(s.pcd) << ",\n  \"mesh_fscore\": " << Json(s.mesh)
      << ",\n  \"mesh_watertight\": " << (r.mesh.watertight ? "true" : "false")
      << ",\n  \"f_auc\": " << Num(s.f_auc) << ",\n  \"rollouts\": {\"steps\": " << r.rollouts.size()
      << ", \"corr_mean\": " << Num(corr_mean) << ", \"corr_steps\": " << corr_n
      << ", \"regret_f5_sum\": " << (r.rollouts.empty() ? "null" : Num(regret_sum))
      << "},\n  \"timeline\": [\n    " << timeline.str()
      << "\n  ],\n  \"plan_steps\": [\n    " << steps.str()
      << "\n  ],\n  \"timings_ms\": {\"tracker_per_frame\": " << Num(r.tracker_ms_median)
      << ", \"fusion_per_keyframe\": " << Num(r.fusion_ms_median) << ", \"planner_per_step\": "
      << Num(planning_median) << ", \"meshing\": "
      << Num(r.mesh.extraction_ms) << "},\n  \"frames\": {\"published\": " << r.frames_published
      << ", \"tracked\": " << r.frames_tracked << ", \"keyframes\": " << r.keyframes
      << ", \"dropped\": " << r.frames_missing << "},\n  \"fused_points\": " << r.cloud.num_points
      << ",\n  \"log\": " << Quote(info.log) << ",\n  \"wall_s\": " << Num(r.wall_s) << "\n}\n";
    if (!j) throw std::runtime_error(path + ": cannot write the report");
  }
  {
    const std::string path = dir + "/report.md";
    std::ofstream m(path);
    m << "# Episode: " << info.object << ", planner " << info.planner << ", seed " << info.seed << ", "
      << info.budget_s << " s, " << info.pose_source << " poses, " << info.mode << "\n\n"
      << "| | F@2 | F@5 | F@10 |\n|---|---|---|---|\n";
    char row[200];
    std::snprintf(row, sizeof(row), "| PCD-PCD | %.3f | %.3f | %.3f |\n| Mesh-Mesh | %.3f | %.3f | %.3f |\n",
                  s.pcd[0].f, s.pcd[1].f, s.pcd[2].f, s.mesh[0].f, s.mesh[1].f, s.mesh[2].f);
    m << row << "\nMesh closed: " << (r.mesh.watertight ? "yes" : "no") << ". F-AUC (PCD F@5 over time): "
      << Num(s.f_auc) << ". " << r.keyframes << " keyframes of " << r.frames_published << " frames ("
      << r.frames_missing << " not tracked); " << r.cloud.num_points << " fused points; " << Num(r.wall_s)
      << " s wall.\n\n## Plan steps\n\n| t (s) | action | -x | -y | +z | q95 of U | planning (ms) |\n"
      << "|---|---|---|---|---|---|---|\n";
    for (size_t i = 0; i < r.plans.size(); ++i) {
      const auto& p = r.plans[i];
      m << "| " << Num(r.plan_t_s[i]) << " | " << ActionName(p.chosen_action);
      for (int a = 0; a < 3; ++a) m << " | " << (a < p.num_actions ? Num(p.score[a]) : "");
      m << " | " << (p.num_directions > 0 ? Num(p.u_q95) : "-") << " | " << Num(p.total_ms) << " |\n";
    }
    int fallbacks = 0;
    for (const auto& p : r.plans) fallbacks += p.fallback != aurora::plan_record_t::FALLBACK_NONE;
    if (fallbacks > 0) {
      m << "\n**" << fallbacks << " of " << r.plans.size()
        << " plans were made after a timed-out wait** (the tracker pose or fusion's cloud of the "
           "keyframes up to the segment end did not come in time): see plan_steps[].fallback.\n";
    }
    if (!r.rollouts.empty()) {
      m << "\n## Counterfactual rollouts (each action for one segment from the same state)\n\n"
        << "| step | F@5 before | gain -x | gain -y | gain +z | chosen | corr(scores, gains) | regret |\n"
        << "|---|---|---|---|---|---|---|---|\n";
      for (const StepRollout& ro : r.rollouts) {
        m << "| " << ro.step << " | " << Num(ro.f5_before) << " | " << Num(ro.f5_gain[0]) << " | "
          << Num(ro.f5_gain[1]) << " | " << Num(ro.f5_gain[2]) << " | "
          << ActionName(static_cast<int8_t>(ro.chosen == 0 ? aurora::hand_command_t::AXIS_NEG_X
                                            : ro.chosen == 1 ? aurora::hand_command_t::AXIS_NEG_Y
                                                             : aurora::hand_command_t::AXIS_POS_Z))
          << " | " << (std::isfinite(ro.corr) ? Num(ro.corr) : "-") << " | " << Num(ro.regret) << " |\n";
      }
      m << "\nCorr. (mean over " << corr_n << " steps): " << Num(corr_mean) << "; regret (sum of F@5 gain lost "
        << "against the best action): " << Num(regret_sum) << ".\n";
    }
    m << "\n## PCD F@5 over time\n\n| t (s) |";
    for (size_t k = 0; k < s.f5_at_second.size(); k += 3) m << " " << k << " |";
    m << "\n|---|";
    for (size_t k = 0; k < s.f5_at_second.size(); k += 3) m << "---|";
    m << "\n| F@5 |";
    for (size_t k = 0; k < s.f5_at_second.size(); k += 3) m << " " << Num(std::round(s.f5_at_second[k] * 1000) / 1000) << " |";
    m << "\n\n![PCD F@5 over time, replanning instants dashed](f5.png)\n\n";
    if (have_q95) {
      m << "![q95 of U over time](q95.png)\n\n";
    } else {
      m << "q95 of U: none (the planner '" << info.planner << "' does not estimate U).\n\n";
    }
    m << "## Mesh (top) beside the ground truth (bottom)\n\n![mesh and ground truth](mesh.png)\n";
    m << "\nFiles: `fused.ply` (the final fused cloud), `mesh.ply` (the mesh), `report.json`.\n";
    if (!info.log.empty()) m << "Recorded log: `" << info.log << "`.\n";
    if (!m) throw std::runtime_error(path + ": cannot write the report");
  }
}

}  // namespace aurora::eval
