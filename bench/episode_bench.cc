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


#include "common/bus/allocator_tuning.h"
#include "common/mesh/object_library.h"
#include "common/config/config_loader.h"
#include "eval/episode_runner.h"
#include "eval/metrics.h"
#include "services/planner/planner_service.h"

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
  r.pcd = aurora::eval::PointCloudFScores(aurora::eval::Points(rec.cloud), rec.truth.mesh, 10000, 1);
  r.mesh = aurora::eval::MeshFScores(aurora::eval::Mesh(rec.mesh), rec.truth.mesh, 10000, 2);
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
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--planner" && i + 1 < argc) {
      strategy = argv[++i];
    } else {
      objects.push_back(argv[i]);
    }
  }
  if (objects.empty()) objects = aurora::mesh::KnownObjectNames();
  char tmpl[] = "/tmp/aurora_episode_XXXXXX";
  const std::string work = mkdtemp(tmpl);
  const auto planner = aurora::config::LoadConfig<aurora::config::PlannerOptions>(config_dir + "/planner.pbtxt");
  std::printf("in-process lockstep episodes, true poses, planner '%s', budget %.0f s, one core\n",
              strategy.c_str(), planner.budget_s());
  std::printf("%-13s %7s %8s %5s %7s %8s  %-17s %-17s %6s\n", "object", "wall s", "mesh s", "kf", "points",
              "tris", "PCD F@2/5/10", "Mesh F@2/5/10", "closed");
  std::string json = "{\"bench\":\"episode\",\"planner\":\"" + strategy + "\",\"episodes\":{";
  double worst_wall = 0, worst_meshing_ms = 0;
  bool first = true;
  for (const std::string& object : objects) {
    const EpisodeResult r = RunEpisode(config_dir, object, work, strategy);
    worst_wall = std::max(worst_wall, r.wall_s);
    if (!r.finished) {
      std::printf("%-13s %7.1f  did not finish (no mesh)\n", object.c_str(), r.wall_s);
      continue;
    }
    worst_meshing_ms = std::max(worst_meshing_ms, r.meshing_ms);
    std::printf("%-13s %7.2f %8.2f %5d %7d %8d  %.2f/%.2f/%.2f    %.2f/%.2f/%.2f    %6s\n", object.c_str(),
                r.wall_s, r.meshing_ms / 1e3, r.keyframes, r.points, r.triangles, r.pcd[0].f, r.pcd[1].f, r.pcd[2].f,
                r.mesh[0].f, r.mesh[1].f, r.mesh[2].f, r.closed ? "yes" : "no");
    char buf[400];
    std::snprintf(buf, sizeof(buf),
                  "%s\"%s\":{\"wall_s\":%.3f,\"meshing_s\":%.3f,\"keyframes\":%d,\"points\":%d,\"pcd_fscore\":{\"2mm\":%.4f,"
                  "\"5mm\":%.4f,\"10mm\":%.4f},\"mesh_fscore\":{\"2mm\":%.4f,\"5mm\":%.4f,\"10mm\":%.4f},"
                  "\"mesh_watertight\":%s}",
                  first ? "" : ",", object.c_str(), r.wall_s, r.meshing_ms / 1e3, r.keyframes, r.points, r.pcd[0].f,
                  r.pcd[1].f, r.pcd[2].f, r.mesh[0].f, r.mesh[1].f, r.mesh[2].f,
                  r.closed ? "true" : "false");
    json += buf;
    first = false;
  }
  std::printf("slowest episode: %.2f s wall for %.0f s of rig time (target <= 5 s); slowest meshing of the "
              "final cloud %.2f s (target <= 3 s)\n", worst_wall, planner.budget_s(), worst_meshing_ms / 1e3);
  std::printf("%s},\"worst_wall_s\":%.3f,\"target_wall_s\":5,\"worst_meshing_s\":%.3f,\"target_meshing_s\":3}\n",
              json.c_str(), worst_wall, worst_meshing_ms / 1e3);
  return 0;
}
