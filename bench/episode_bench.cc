// aurora bench episode [OBJECT...]: whole closed-loop episodes in process, in lockstep, with
// true poses — hand (the clock), sim camera, tracker, fusion, planner (the configured
// strategy: fixed Z-X-Y-Z-X until Ray-GPIS lands), 30 s budget — one per object: wall time,
// PCD-PCD and Mesh-Mesh F@2/5/10 against the object's mesh, and whether the mesh is closed.
// Targets (issue 4): a 30 s episode in <= 5 s wall; Mesh F@5 >= 0.90, PCD F@5 >= 0.85.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "bench/bench_json.h"
#include "common/bus/allocator_tuning.h"
#include "common/config/config_loader.h"
#include "common/mesh/object_library.h"
#include "common/wire/cloud_wire.h"
#include "eval/episode_runner.h"
#include "eval/metrics.h"
#include "services/planner/planner_service.h"
#include "tools/flags.h"

namespace {

struct EpisodeResult {
  double wall_s = 0;
  int keyframes = 0, points = 0, triangles = 0;
  double meshing_ms = 0;
  bool closed = false, finished = false;
  std::vector<aurora::eval::FScore> pcd, mesh;
};

EpisodeResult RunEpisode(const std::string& config_dir, const std::string& object,
                         const std::string& work_dir, const std::string& planner) {
  aurora::eval::EpisodeSpec spec;
  spec.object = object;
  spec.config_dir = config_dir;
  spec.work_dir = work_dir;
  spec.planner = planner;
  const aurora::eval::EpisodeRecord rec = aurora::eval::RunInProcess(spec);
  EpisodeResult r;
  r.finished = rec.finished;
  r.wall_s = rec.wall_s;
  if (!r.finished) return r;
  r.keyframes = rec.cloud.num_keyframes;
  r.points = rec.cloud.num_points;
  r.triangles = rec.mesh.num_triangles;
  r.meshing_ms = rec.mesh.extraction_ms;
  r.closed = rec.mesh.watertight;
  r.pcd = aurora::eval::PointCloudFScores(aurora::wire::PointsFromLcm(rec.cloud), rec.truth.mesh,
                                          10000, 1);
  r.mesh = aurora::eval::MeshFScores(aurora::wire::FromLcm(rec.mesh), rec.truth.mesh, 10000, 2);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  aurora::bus::KeepLargeBuffersInHeap();
  const std::string config_dir = AURORA_CONFIG_DIR_FOR_BENCH;
  // aurora-bench-episode [--planner P] [OBJECT ...]: the fixed Z-X-Y-Z-X schedule by default
  // (the table), every built-in object by default.
  std::vector<std::string> objects;
  std::string strategy = "fixed";
  CLI::App app{
      "Whole closed-loop episodes in process, in lockstep, with true poses, one per object.",
      "aurora-bench-episode"};
  app.add_option("--planner", strategy, "the planner strategy")->capture_default_str();
  app.add_option("OBJECT", objects, "objects (default: every built-in one)");
  if (const auto code = aurora::tools::ParseFlags(app, argc, argv)) return *code;
  if (objects.empty()) objects = aurora::mesh::KnownObjectNames();
  char tmpl[] = "/tmp/aurora_episode_XXXXXX";
  const std::string work = mkdtemp(tmpl);
  const auto planner =
      aurora::config::LoadConfig<aurora::config::PlannerOptions>(config_dir + "/planner.pbtxt");
  std::printf("in-process lockstep episodes, true poses, planner '%s', budget %.0f s, one core\n",
              strategy.c_str(), planner.budget_s());
  std::printf("%-13s %7s %8s %5s %7s %8s  %-17s %-17s %6s\n", "object", "wall s", "mesh s", "kf",
              "points", "tris", "PCD F@2/5/10", "Mesh F@2/5/10", "closed");
  aurora::bench::Json episodes = aurora::bench::Json::object();
  double worst_wall = 0, worst_meshing_ms = 0;
  for (const std::string& object : objects) {
    const EpisodeResult r = RunEpisode(config_dir, object, work, strategy);
    worst_wall = std::max(worst_wall, r.wall_s);
    if (!r.finished) {
      std::printf("%-13s %7.1f  did not finish (no mesh)\n", object.c_str(), r.wall_s);
      continue;
    }
    worst_meshing_ms = std::max(worst_meshing_ms, r.meshing_ms);
    std::printf("%-13s %7.2f %8.2f %5d %7d %8d  %.2f/%.2f/%.2f    %.2f/%.2f/%.2f    %6s\n",
                object.c_str(), r.wall_s, r.meshing_ms / 1e3, r.keyframes, r.points, r.triangles,
                r.pcd[0].f, r.pcd[1].f, r.pcd[2].f, r.mesh[0].f, r.mesh[1].f, r.mesh[2].f,
                r.closed ? "yes" : "no");
    auto fscores = [](const std::vector<aurora::eval::FScore>& f) {
      return aurora::bench::Json{{"2mm", aurora::bench::Round(f[0].f, 4)},
                                 {"5mm", aurora::bench::Round(f[1].f, 4)},
                                 {"10mm", aurora::bench::Round(f[2].f, 4)}};
    };
    episodes[object] = {{"wall_s", aurora::bench::Round(r.wall_s, 3)},
                        {"meshing_s", aurora::bench::Round(r.meshing_ms / 1e3, 3)},
                        {"keyframes", r.keyframes},
                        {"points", r.points},
                        {"pcd_fscore", fscores(r.pcd)},
                        {"mesh_fscore", fscores(r.mesh)},
                        {"mesh_watertight", r.closed}};
  }
  std::printf(
      "slowest episode: %.2f s wall for %.0f s of rig time (target <= 5 s); slowest meshing of the "
      "final cloud %.2f s (target <= 3 s)\n",
      worst_wall, planner.budget_s(), worst_meshing_ms / 1e3);
  aurora::bench::PrintJsonLine(
      {{"bench", "episode"},
       {"planner", strategy},
       {"episodes", episodes},
       {"worst_wall_s", aurora::bench::Round(worst_wall, 3)},
       {"target_wall_s", 5},
       {"worst_meshing_s", aurora::bench::Round(worst_meshing_ms / 1e3, 3)},
       {"target_meshing_s", 3}});
  return 0;
}
