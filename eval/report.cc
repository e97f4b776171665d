#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "aurora/hand_command_t.hpp"
#include "aurora/object_pose_t.hpp"
#include "common/mesh/mesh_io.h"
#include "common/mesh/surface_sampling.h"
#include "common/wire/axis_wire.h"
#include "common/wire/cloud_wire.h"
#include "eval/mesh_render.h"
#include "eval/plot.h"

namespace aurora::eval {
namespace {

using Json = nlohmann::ordered_json;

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

// F-scores at 2, 5 and 10 mm, to 4 decimals.
Json FScoresJson(const std::vector<FScore>& f) {
  auto round4 = [](double v) { return std::round(v * 1e4) / 1e4; };
  return Json{{"2mm", round4(f[0].f)}, {"5mm", round4(f[1].f)}, {"10mm", round4(f[2].f)}};
}

// A figure to 6 significant digits; null when it is not finite (NaN: undefined).
Json Number(double v) {
  if (!std::isfinite(v)) return Json();
  char b[32];
  std::snprintf(b, sizeof(b), "%.6g", v);
  return std::strtod(b, nullptr);
}

// The same figure as Markdown text ("null" when not finite).
std::string Num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof(b), "%.6g", v);
  return b;
}

// An action index into planner::kActions (-x, -y, +z) as its name.
const char* RolloutActionName(int index) {
  return ActionName(static_cast<int8_t>(index == 0   ? aurora::hand_command_t::AXIS_NEG_X
                                        : index == 1 ? aurora::hand_command_t::AXIS_NEG_Y
                                                     : aurora::hand_command_t::AXIS_POS_Z));
}

// Corr.: the mean over the steps where it is defined (the scores or the gains not all equal).
struct RolloutSummary {
  double corr_mean = std::numeric_limits<double>::quiet_NaN();
  int corr_steps = 0;
  double regret_sum = 0;
};

RolloutSummary SummarizeRollouts(const std::vector<StepRollout>& rollouts) {
  RolloutSummary s;
  double corr_sum = 0;
  for (const StepRollout& ro : rollouts) {
    if (std::isfinite(ro.corr)) {
      corr_sum += ro.corr;
      ++s.corr_steps;
    }
    s.regret_sum += ro.regret;
  }
  if (s.corr_steps > 0) s.corr_mean = corr_sum / s.corr_steps;
  return s;
}

double MedianPlanningMs(const std::vector<aurora::plan_record_t>& plans) {
  std::vector<double> planning;
  for (const auto& p : plans) planning.push_back(p.total_ms);
  std::sort(planning.begin(), planning.end());
  return planning.empty() ? std::numeric_limits<double>::quiet_NaN()
                          : planning[planning.size() / 2];
}

bool HasQ95(const EpisodeScores& s) {
  bool have_q95 = false;
  for (double q : s.q95_at_second) have_q95 |= std::isfinite(q);
  return have_q95;
}

const char* PoseSourceName(int8_t source) {
  switch (source) {
    case aurora::object_pose_t::POSE_SOURCE_TRUE:
      return "true";
    case aurora::object_pose_t::POSE_SOURCE_TRUE_NOISE:
      return "true_noise";
    case aurora::object_pose_t::POSE_SOURCE_TRACKER:
      return "tracker";
    default:
      return "none";
  }
}

Json QuantilesJson(const Quantiles& q) {
  return Json{{"median", Number(q.median)}, {"p95", Number(q.p95)}, {"max", Number(q.max)}};
}

Json TrackingJson(const TrackingScores& t, const EpisodeRecord& r) {
  Json j{{"source", PoseSourceName(r.pose_source)},
         {"frames", t.frames},
         {"lost_frames", t.lost_frames},
         {"scored_frames", t.scored_frames}};
  if (t.has_truth) {
    j["rot_err_deg"] = QuantilesJson(t.rot_err_deg);
    j["trans_err_mm"] = QuantilesJson(t.trans_err_mm);
    j["add_auc"] = Number(t.add_auc);
    j["adds_auc"] = Number(t.adds_auc);
  } else {
    j["rot_err_deg"] = Json();
    j["trans_err_mm"] = Json();
    j["add_auc"] = Json();
    j["adds_auc"] = Json();
  }
  // The mask's IoU against the truth: median, 5th percentile (its worst tail) and max.
  j["mask_iou"] = t.mask_iou_frames == 0 ? Json()
                                         : Json{{"median", Number(t.mask_iou.median)},
                                                {"p5", Number(t.mask_iou.p95)},
                                                {"max", Number(t.mask_iou.max)},
                                                {"frames", t.mask_iou_frames}};
  const Eigen::Quaterniond q(t.X_OtrueO.linear());
  const Eigen::Vector3d p = t.X_OtrueO.translation();
  j["first_frame_alignment"] =
      Json{{"p_m", {Number(p.x()), Number(p.y()), Number(p.z())}},
           {"q_wxyz", {Number(q.w()), Number(q.x()), Number(q.y()), Number(q.z())}}};
  return j;
}

Json PlanStepJson(const EpisodeRecord& r, size_t i) {
  const auto& p = r.plans[i];
  Json step;
  step["t_s"] = Number(r.plan_t_s[i]);
  step["action"] = ActionName(p.chosen_action);
  Json scores = Json::object();
  for (int a = 0; a < p.num_actions; ++a) scores[ActionName(p.action[a])] = Number(p.score[a]);
  step["scores"] = scores;
  step["planning_ms"] = Number(p.total_ms);
  step["cloud_points"] = p.cloud_points;
  step["keyframes_wanted"] = p.keyframes_wanted;
  step["keyframes_used"] = p.keyframes_used;
  step["fallback"] = FallbackName(p.fallback);
  if (p.num_directions > 0) {
    step["q95"] = Number(p.u_q95);
    step["hits"] = p.num_hits;
    step["misses"] = p.num_misses;
    step["interpolated"] = p.num_interpolated;
    step["u_eta_max"] = Number(p.u_eta_max);
    step["nbv_dir_W"] =
        Json::array({Number(p.nbv_dir_W[0]), Number(p.nbv_dir_W[1]), Number(p.nbv_dir_W[2])});
  }
  for (const StepRollout& ro : r.rollouts) {
    if (ro.step != p.step) continue;
    Json f5_gain, coverage_gain;
    for (int a = 0; a < 3; ++a) {
      f5_gain[RolloutActionName(a)] = Number(ro.f5_gain[a]);
      coverage_gain[RolloutActionName(a)] = Number(ro.coverage_gain[a]);
    }
    step["actual_f5_gain"] = f5_gain;
    step["actual_coverage_gain"] = coverage_gain;
    step["corr"] = Number(ro.corr);
    step["regret"] = Number(ro.regret);
  }
  return step;
}

// One paragraph of the mesh checks (mesh_checks in report.json).
std::string MeshChecksMarkdown(const MeshEvaluation& e) {
  std::ostringstream m;
  if (!e.has_mesh) {
    m << "\n**No mesh**: " << e.no_mesh_reason << ".\n";
    return m.str();
  }
  if (!e.fallback.empty()) m << "\n**Mesh from fusion's fallback**: " << e.fallback << ".\n";
  const mesh::MeshChecks& c = e.final_mesh.checks;
  m << "\nMesh checks: closed " << (c.closed ? "yes" : "no") << ", manifold "
    << (c.manifold ? "yes" : "no") << ", " << c.self_intersections << " self-intersections, "
    << c.components << " component(s), " << c.triangles << " triangles; farthest vertex "
    << Num(1e3 * e.final_mesh.max_distance_from_cloud_m) << " mm from the fused cloud, "
    << Num(100 * e.final_mesh.area_beyond_5mm) << " % of the area beyond 5 mm.\n";
  return m.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw std::runtime_error(path + ": cannot write the report");
}

}  // namespace

const char* ActionName(int8_t a) { return wire::AxisName(a); }

namespace {

std::vector<Eigen::Vector3f> Moved(const Eigen::Isometry3d& X, std::vector<Eigen::Vector3f> p) {
  const Eigen::Isometry3f Xf = X.cast<float>();
  for (Eigen::Vector3f& x : p) x = Xf * x;
  return p;
}

mesh::TriangleMesh AlignedMesh(const EpisodeRecord& r, const EpisodeScores& s) {
  return MovedMesh(s.tracking.X_OtrueO, wire::FromLcm(r.mesh));
}

// The timeline's truth samples that the first non-empty cloud (each second's cloud already in
// the truth's frame) did not come within 5 mm of, and the share of them each second's cloud did.
void ScoreUnseenRecall(const std::vector<std::vector<Eigen::Vector3f>>& clouds_Otrue,
                       const std::vector<Eigen::Vector3f>& truth, EpisodeScores* s) {
  constexpr double kTolerance_m = 0.005;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s->unseen_recall_at_second.assign(clouds_Otrue.size(), nan);
  s->unseen_r_auc = nan;
  size_t first = 0;
  while (first < clouds_Otrue.size() && clouds_Otrue[first].empty()) ++first;
  if (first == clouds_Otrue.size()) return;
  const std::vector<double> to_first = NearestDistances(truth, clouds_Otrue[first]);
  std::vector<Eigen::Vector3f> hidden;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (to_first[i] > kTolerance_m) hidden.push_back(truth[i]);
  }
  s->unseen_samples = static_cast<int>(hidden.size());
  if (hidden.empty()) return;
  for (size_t k = 0; k < clouds_Otrue.size(); ++k) {
    double seen = 0;
    if (!clouds_Otrue[k].empty()) {
      for (double d : NearestDistances(hidden, clouds_Otrue[k])) seen += d <= kTolerance_m ? 1 : 0;
    }
    s->unseen_recall_at_second[k] = seen / static_cast<double>(hidden.size());
  }
  s->unseen_r_auc = FAuc(s->unseen_recall_at_second);
}

}  // namespace

EpisodeScores Score(const EpisodeRecord& r, bool compare_poisson) {
  EpisodeScores s;
  s.tracking = ScoreTracking(r.poses, r.truth.mesh, r.start_utime);
  const Eigen::Isometry3d& X_OtrueO = s.tracking.X_OtrueO;
  s.pcd = PointCloudFScores(Moved(X_OtrueO, wire::PointsFromLcm(r.cloud)), r.truth.mesh, 10000, 1);
  // No mesh (a cloud with no surface, an episode that did not end): F = 0, and mesh_checks
  // says why.
  s.mesh = !HasSurfaceArea(wire::FromLcm(r.mesh))
               ? std::vector<FScore>{{0.002}, {0.005}, {0.010}}
               : MeshFScores(AlignedMesh(r, s), r.truth.mesh, 10000, 2);
  s.meshes = EvaluateMeshes(r, config::MeshingOptions(), compare_poisson, X_OtrueO);
  size_t plan = 0;
  double q95 = std::numeric_limits<double>::quiet_NaN();
  // The timeline's truth samples (PointCloudFScores' 4000 with seed 3), drawn once, and each
  // second's cloud moved into the truth's frame once, for F@5 and the unseen recall.
  // Only when some second has a cloud (as before: a record without clouds needs no truth).
  const bool any_cloud =
      std::any_of(r.cloud_at_second.begin(), r.cloud_at_second.end(),
                  [](const std::vector<Eigen::Vector3f>& c) { return !c.empty(); });
  const std::vector<Eigen::Vector3f> truth =
      any_cloud ? mesh::SampleSurface(r.truth.mesh, 4000, 3) : std::vector<Eigen::Vector3f>();
  std::vector<std::vector<Eigen::Vector3f>> clouds_Otrue;
  for (const std::vector<Eigen::Vector3f>& cloud : r.cloud_at_second) {
    clouds_Otrue.push_back(Moved(X_OtrueO, cloud));
  }
  for (size_t k = 0; k < clouds_Otrue.size(); ++k) {
    s.f5_at_second.push_back(clouds_Otrue[k].empty() ? 0.0 : FScores(clouds_Otrue[k], truth)[1].f);
    while (plan < r.plans.size() && r.plan_t_s[plan] <= static_cast<double>(k) + 1e-9) {
      if (r.plans[plan].num_directions > 0) q95 = r.plans[plan].u_q95;
      ++plan;
    }
    s.q95_at_second.push_back(q95);
  }
  s.f_auc = FAuc(s.f5_at_second);
  ScoreUnseenRecall(clouds_Otrue, truth, &s);
  return s;
}

void WriteReportFigures(const std::string& dir, const ReportInfo& info, const EpisodeRecord& r,
                        const EpisodeScores& s) {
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
  spec.title = "F@5 over time (" + info.object + ", " + info.planner + ")";
  WriteLinePlotPng(dir + "/f5.png", spec,
                   {{"PCD F@5", t_s, s.f5_at_second, kPlotBlue},
                    {"Mesh F@5 (timeline)", t_s, s.meshes.f5_mesh_at_second, kPlotRed}});
  spec.title = "q95 of U over time (" + info.planner + ")";
  spec.y_label = "q95(U)";
  spec.y_range.reset();
  WriteLinePlotPng(dir + "/q95.png", spec, {{"q95(U)", t_s, s.q95_at_second, kPlotRed}});
  if (!r.mesh.triangle.empty()) {
    // In the truth's frame (the alignment the scores use), coloured as mesh.ply: each vertex
    // takes its nearest fused point's colour (a cloud without colour leaves the tint).
    const mesh::TriangleMesh aligned = AlignedMesh(r, s);
    std::vector<Rgb> rgb;
    if (r.cloud.num_points > 0 && r.cloud.num_colors == r.cloud.num_points) {
      for (const auto& c : VertexColors(wire::FromLcm(r.mesh), r.cloud))
        rgb.push_back({c[0], c[1], c[2]});
    }
    WriteMeshComparisonPng(dir + "/mesh.png", aligned, r.truth.mesh, 3, 320,
                           rgb.size() == aligned.vertices.size() ? &rgb : nullptr);
  }
  const TrackingScores& t = s.tracking;
  if (t.has_truth && !t.t_s.empty()) {
    PlotSpec e;
    e.title = "Tracking error against the truth (" + info.pose_source + " poses)";
    e.x_label = "rig time [s]";
    e.y_label = "deg | mm";
    e.x_range = AxisRange{0, std::max(1.0, info.budget_s)};
    WriteLinePlotPng(dir + "/tracking.png", e,
                     {{"rotation [deg]", t.t_s, t.rot_err_deg_series, kPlotBlue},
                      {"translation [mm]", t.t_s, t.trans_err_mm_series, kPlotRed}});
  }
}

void WriteReportPly(const std::string& dir, const EpisodeRecord& r) {
  // Per-vertex RGB: the fused cloud's own colour, the mesh's from its nearest fused point.
  const mesh::TriangleMesh m = wire::FromLcm(r.mesh);
  SaveColoredPly(dir + "/mesh.ply", m, VertexColors(m, r.cloud));
  mesh::TriangleMesh cloud_only;
  cloud_only.vertices = wire::PointsFromLcm(r.cloud);
  SaveColoredPly(dir + "/fused.ply", cloud_only, VertexColors(cloud_only, r.cloud));
}

nlohmann::ordered_json ReportJson(const ReportInfo& info, const EpisodeRecord& r,
                                  const EpisodeScores& s) {
  const RolloutSummary rollouts = SummarizeRollouts(r.rollouts);
  Json j;
  j["object"] = info.object;
  j["planner"] = info.planner;
  j["seed"] = info.seed;
  j["budget_s"] = Number(info.budget_s);
  j["mode"] = info.mode;
  j["pose_source"] = info.pose_source;
  j["mask_source"] = info.mask_source;
  j["pcd_fscore"] = FScoresJson(s.pcd);
  j["mesh_fscore"] = FScoresJson(s.mesh);
  j["mesh_watertight"] = static_cast<bool>(r.mesh.watertight);
  j["tracking"] = TrackingJson(s.tracking, r);
  j["mesh_checks"] = MeshChecksJson(r, s.meshes);
  j["f_auc"] = Number(s.f_auc);
  j["unseen_r_auc"] = Number(s.unseen_r_auc);
  j["unseen_samples"] = s.unseen_samples;
  j["rollouts"] =
      Json{{"steps", r.rollouts.size()},
           {"corr_mean", Number(rollouts.corr_mean)},
           {"corr_steps", rollouts.corr_steps},
           {"regret_f5_sum", r.rollouts.empty() ? Json() : Number(rollouts.regret_sum)}};
  Json timeline = Json::array();
  for (size_t k = 0; k < s.f5_at_second.size(); ++k) {
    timeline.push_back(Json{
        {"t_s", k},
        {"f5_pcd", Number(s.f5_at_second[k])},
        {"f5_mesh",
         k < s.meshes.f5_mesh_at_second.size() ? Number(s.meshes.f5_mesh_at_second[k]) : Json()},
        {"q95", Number(s.q95_at_second[k])},
        {"unseen_recall",
         k < s.unseen_recall_at_second.size() ? Number(s.unseen_recall_at_second[k]) : Json()}});
  }
  j["timeline"] = timeline;
  Json steps = Json::array();
  for (size_t i = 0; i < r.plans.size(); ++i) steps.push_back(PlanStepJson(r, i));
  j["plan_steps"] = steps;
  j["timings_ms"] = Json{{"tracker_per_frame", Number(r.tracker_ms_median)},
                         {"fusion_per_keyframe", Number(r.fusion_ms_median)},
                         {"planner_per_step", Number(MedianPlanningMs(r.plans))},
                         {"meshing", Number(r.mesh.extraction_ms)}};
  j["timings_ms"].update(MeshTimingsJson(s.meshes));
  j["frames"] = Json{{"published", r.frames_published},
                     {"tracked", r.frames_tracked},
                     {"keyframes", r.keyframes},
                     {"dropped", r.frames_missing}};
  j["fused_points"] = r.cloud.num_points;
  j["log"] = info.log;
  j["wall_s"] = Number(r.wall_s);
  return j;
}

std::string ReportMarkdown(const ReportInfo& info, const EpisodeRecord& r, const EpisodeScores& s) {
  std::ostringstream m;
  m << "# Episode: " << info.object << ", planner " << info.planner << ", seed " << info.seed
    << ", " << info.budget_s << " s, " << info.pose_source << ", " << info.mask_source << ", "
    << info.mode << "\n\n"
    << "| | F@2 | F@5 | F@10 |\n|---|---|---|---|\n";
  char row[200];
  std::snprintf(row, sizeof(row),
                "| PCD-PCD | %.3f | %.3f | %.3f |\n| Mesh-Mesh | %.3f | %.3f | %.3f |\n",
                s.pcd[0].f, s.pcd[1].f, s.pcd[2].f, s.mesh[0].f, s.mesh[1].f, s.mesh[2].f);
  m << row << MeshChecksMarkdown(s.meshes)
    << "\nMesh closed: " << (r.mesh.watertight ? "yes" : "no")
    << ". F-AUC (PCD F@5 over time): " << Num(s.f_auc) << ". " << r.keyframes << " keyframes of "
    << r.frames_published << " frames (" << r.frames_missing << " not tracked); "
    << r.cloud.num_points << " fused points; " << Num(r.wall_s)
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
    const RolloutSummary rollouts = SummarizeRollouts(r.rollouts);
    m << "\n## Counterfactual rollouts (each action for one segment from the same state)\n\n"
      << "| step | F@5 before | gain -x | gain -y | gain +z | chosen | corr(scores, gains) | "
         "regret |\n"
      << "|---|---|---|---|---|---|---|---|\n";
    for (const StepRollout& ro : r.rollouts) {
      m << "| " << ro.step << " | " << Num(ro.f5_before) << " | " << Num(ro.f5_gain[0]) << " | "
        << Num(ro.f5_gain[1]) << " | " << Num(ro.f5_gain[2]) << " | "
        << RolloutActionName(ro.chosen) << " | " << (std::isfinite(ro.corr) ? Num(ro.corr) : "-")
        << " | " << Num(ro.regret) << " |\n";
    }
    m << "\nCorr. (mean over " << rollouts.corr_steps << " steps): " << Num(rollouts.corr_mean)
      << "; regret (sum of F@5 gain lost against the best action): " << Num(rollouts.regret_sum)
      << ".\n";
  }
  m << "\n## PCD F@5 over time\n\n| t (s) |";
  for (size_t k = 0; k < s.f5_at_second.size(); k += 3) m << " " << k << " |";
  m << "\n|---|";
  for (size_t k = 0; k < s.f5_at_second.size(); k += 3) m << "---|";
  m << "\n| F@5 |";
  for (size_t k = 0; k < s.f5_at_second.size(); k += 3) {
    m << " " << Num(std::round(s.f5_at_second[k] * 1000) / 1000) << " |";
  }
  m << "\n\n![PCD F@5 over time, replanning instants dashed](f5.png)\n\n";
  if (HasQ95(s)) {
    m << "![q95 of U over time](q95.png)\n\n";
  } else {
    m << "q95 of U: none (the planner '" << info.planner << "' does not estimate U).\n\n";
  }
  m << "## Mesh (top) beside the ground truth (bottom)\n\n![mesh and ground truth](mesh.png)\n";
  m << "\n## Tracking (" << PoseSourceName(r.pose_source) << " poses)\n\n";
  const TrackingScores& t = s.tracking;
  if (t.has_truth) {
    char line[400];
    std::snprintf(line, sizeof(line),
                  "| | median | p95 | max |\n|---|---|---|---|\n"
                  "| rotation error (deg) | %.3f | %.3f | %.3f |\n"
                  "| translation error (mm) | %.3f | %.3f | %.3f |\n\n",
                  t.rot_err_deg.median, t.rot_err_deg.p95, t.rot_err_deg.max, t.trans_err_mm.median,
                  t.trans_err_mm.p95, t.trans_err_mm.max);
    m << line << "ADD AUC " << Num(t.add_auc) << ", ADD-S AUC " << Num(t.adds_auc)
      << " (0-10 cm, percent); " << t.lost_frames << " of " << t.frames
      << " frames lost. Errors after the first-frame alignment (no ICP).\n\n"
      << "![tracking error over time](tracking.png)\n";
  } else {
    m << t.lost_frames << " of " << t.frames << " frames lost; no truth to score poses.\n";
  }
  if (t.mask_iou_frames > 0) {
    m << "\nMask IoU against the truth: median " << Num(t.mask_iou.median) << ", 5th percentile "
      << Num(t.mask_iou.p95) << " over " << t.mask_iou_frames << " frames.\n";
  }
  m << "\nFiles: `fused.ply` (the final fused cloud), `mesh.ply` (the mesh), `report.json`.\n";
  if (!info.log.empty()) m << "Recorded log: `" << info.log << "`.\n";
  return m.str();
}

void WriteReport(const std::string& dir, const ReportInfo& info, const EpisodeRecord& r,
                 const EpisodeScores& s) {
  WriteReportFigures(dir, info, r, s);
  WriteReportPly(dir, r);
  WriteText(dir + "/report.json", ReportJson(info, r, s).dump(2) + "\n");
  WriteText(dir + "/report.md", ReportMarkdown(info, r, s));
}

}  // namespace aurora::eval
