// aurora bench meshing_options: one episode's final mesh made again under variants of the
// meshing options, scored against the truth — to compare meshing choices on the same
// evidence without running the episode again.
//
//   aurora-bench-meshing_options --object NAME|PATH [--planner fixed] [--seed 1] --cache DIR
//       [--variant 'NAME=VOLUME OPTIONS TEXT' ...] [--slices DIR]
//
// Runs the in-process, true-pose episode once and keeps what meshing needs (the final cloud
// with its view directions, every keyframe's cropped depth, the truth and the first-frame
// alignment) in DIR/record.bin; later calls read it back. Each variant is MeshingOptions text
// (e.g. 'carve4=volume { unobserved_carve_m: 0.004 }'); "default" (no text) is always first
// and is checked against the mesh fusion sent. Prints per variant the Mesh F@2/5/10, the
// checks, the farthest vertex from the cloud and the time, and what the variant changed in
// the volume against the default: grid points turned outside, and how many of them lie
// inside the truth (a hollowed solid) — with --slices, PNGs of the three mid-planes through
// those points. The last line is one JSON object.
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/bus/allocator_tuning.h"
#include "common/config/config_loader.h"
#include "common/geometry/point_index.h"
#include "common/image/png.h"
#include "common/mesh/mesh_checks.h"
#include "common/wire/cloud_wire.h"
#include "eval/canvas.h"
#include "eval/mesh_report.h"
#include "eval/metrics.h"
#include "eval/run_episode.h"
#include "eval/tracking_metrics.h"
#include "services/fusion/core/free_space_volume.h"
#include "services/fusion/core/mesh_extraction.h"
#include "tools/flags.h"

namespace {

using namespace aurora;

// What meshing needs of an episode.
struct Evidence {
  Eigen::Isometry3d X_OtrueO = Eigen::Isometry3d::Identity();
  mesh::TriangleMesh truth;
  std::vector<fusion::FusedPoint> cloud;
  std::vector<fusion::DepthKeyframe> keyframes;
  size_t fusion_mesh_triangles = 0;
};

template <class T>
void Put(std::ofstream& f, const T& x) {
  f.write(reinterpret_cast<const char*>(&x), sizeof(T));
}
template <class T>
void PutVector(std::ofstream& f, const std::vector<T>& v) {
  Put(f, static_cast<uint64_t>(v.size()));
  f.write(reinterpret_cast<const char*>(v.data()),
          static_cast<std::streamsize>(v.size() * sizeof(T)));
}
template <class T>
void Get(std::ifstream& f, T* x) {
  f.read(reinterpret_cast<char*>(x), sizeof(T));
}
template <class T>
void GetVector(std::ifstream& f, std::vector<T>* v) {
  uint64_t n = 0;
  Get(f, &n);
  if (n > (uint64_t{1} << 32))
    throw std::runtime_error("record.bin: corrupt (a vector of " + std::to_string(n) + ")");
  v->resize(n);
  f.read(reinterpret_cast<char*>(v->data()), static_cast<std::streamsize>(n * sizeof(T)));
}

constexpr uint32_t kMagic = 0x4d534831;  // "MSH1"

void Save(const std::string& path, const Evidence& e) {
  std::ofstream f(path, std::ios::binary);
  Put(f, kMagic);
  Put(f, e.X_OtrueO.matrix());
  PutVector(f, e.truth.vertices);
  PutVector(f, e.truth.triangles);
  PutVector(f, e.cloud);
  Put(f, static_cast<uint64_t>(e.fusion_mesh_triangles));
  Put(f, static_cast<uint64_t>(e.keyframes.size()));
  for (const fusion::DepthKeyframe& kf : e.keyframes) {
    Put(f, kf.utime);
    Put(f, kf.id);
    Put(f, kf.X_CO.matrix());
    Put(f, kf.camera.width_px);
    Put(f, kf.camera.height_px);
    Put(f, kf.camera.fx_px);
    Put(f, kf.camera.fy_px);
    Put(f, kf.camera.cx_px);
    Put(f, kf.camera.cy_px);
    PutVector(f, kf.camera.distortion);
    Put(f, kf.width);
    Put(f, kf.height);
    PutVector(f, kf.depth_mm);
    PutVector(f, kf.rgb);
    PutVector(f, kf.scene_depth_mm);
    Put(f, kf.full_width);
    Put(f, kf.full_height);
    Put(f, kf.crop_u0);
    Put(f, kf.crop_v0);
  }
  if (!f) throw std::runtime_error(path + ": cannot write");
}

Evidence Load(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  uint32_t magic = 0;
  Get(f, &magic);
  if (!f || magic != kMagic) throw std::runtime_error(path + ": not a meshing record");
  Evidence e;
  Eigen::Matrix4d m;
  Get(f, &m);
  e.X_OtrueO.matrix() = m;
  GetVector(f, &e.truth.vertices);
  GetVector(f, &e.truth.triangles);
  GetVector(f, &e.cloud);
  uint64_t n = 0;
  Get(f, &n);
  e.fusion_mesh_triangles = n;
  Get(f, &n);
  e.keyframes.resize(n);
  for (fusion::DepthKeyframe& kf : e.keyframes) {
    Get(f, &kf.utime);
    Get(f, &kf.id);
    Get(f, &m);
    kf.X_CO.matrix() = m;
    Get(f, &kf.camera.width_px);
    Get(f, &kf.camera.height_px);
    Get(f, &kf.camera.fx_px);
    Get(f, &kf.camera.fy_px);
    Get(f, &kf.camera.cx_px);
    Get(f, &kf.camera.cy_px);
    GetVector(f, &kf.camera.distortion);
    Get(f, &kf.width);
    Get(f, &kf.height);
    GetVector(f, &kf.depth_mm);
    GetVector(f, &kf.rgb);
    GetVector(f, &kf.scene_depth_mm);
    Get(f, &kf.full_width);
    Get(f, &kf.full_height);
    Get(f, &kf.crop_u0);
    Get(f, &kf.crop_v0);
  }
  if (!f) throw std::runtime_error(path + ": truncated");
  return e;
}

Evidence RunAndKeep(const std::string& object, const std::string& planner, uint64_t seed,
                    const std::string& dir) {
  eval::RunRequest request;
  request.spec.config_dir = AURORA_CONFIG_DIR_FOR_BENCH;
  request.spec.object = object;
  request.spec.planner = planner;
  request.spec.seed = seed;
  request.spec.true_poses = true;
  request.in_process = true;
  request.out_dir = dir + "/run";
  if (const std::string why = eval::PrepareOutDir(request.out_dir, false); !why.empty()) {
    throw std::runtime_error(why);
  }
  std::string log;
  const eval::EpisodeRecord r = eval::RunEpisode(request, &log);
  if (!r.finished) throw std::runtime_error("the episode did not finish");
  Evidence e;
  e.X_OtrueO = eval::ScoreTracking(r.poses, r.truth.mesh, r.start_utime).X_OtrueO;
  e.truth = r.truth.mesh;
  const std::vector<Eigen::Vector3f> points = aurora::wire::PointsFromLcm(r.cloud);
  e.cloud.resize(points.size());
  const bool view = r.cloud.num_view_dirs == r.cloud.num_points;
  for (size_t i = 0; i < points.size(); ++i) {
    e.cloud[i].p_O = points[i];
    if (view)
      e.cloud[i].view_dir_O = {r.cloud.view_dir[i][0], r.cloud.view_dir[i][1],
                               r.cloud.view_dir[i][2]};
  }
  e.keyframes = r.keyframe_data;
  e.fusion_mesh_triangles = r.mesh.triangle.size();
  return e;
}

// Per grid point: inside the truth (a closed mesh, in O through X_OtrueO^-1), by the parity
// of crossings of a ray along +z from it.
std::vector<uint8_t> InsideTruth(const mesh::ScalarGrid& g, const Evidence& e) {
  const Eigen::Isometry3f X_OOtrue = e.X_OtrueO.inverse().cast<float>();
  std::vector<Eigen::Vector3f> v;
  for (const Eigen::Vector3f& p : e.truth.vertices) v.push_back(X_OOtrue * p);
  std::vector<uint8_t> inside(g.values.size(), 0);
  // A ray along the grid's z axis (the grid is axis-aligned in O); z crossings per column.
  const float jitter_x = 0.137f * g.spacing, jitter_y = 0.291f * g.spacing;
  std::vector<std::vector<float>> crossings(static_cast<size_t>(g.size.x()) * g.size.y());
  for (const Eigen::Vector3i& t : e.truth.triangles) {
    const Eigen::Vector3f &a = v[t[0]], &b = v[t[1]], &c = v[t[2]];
    const float lo_x = std::min({a.x(), b.x(), c.x()}), hi_x = std::max({a.x(), b.x(), c.x()});
    const float lo_y = std::min({a.y(), b.y(), c.y()}), hi_y = std::max({a.y(), b.y(), c.y()});
    const int i0 =
        std::max(0, static_cast<int>(std::floor((lo_x - jitter_x - g.origin.x()) / g.spacing)));
    const int i1 = std::min(
        g.size.x() - 1, static_cast<int>(std::ceil((hi_x - jitter_x - g.origin.x()) / g.spacing)));
    const int j0 =
        std::max(0, static_cast<int>(std::floor((lo_y - jitter_y - g.origin.y()) / g.spacing)));
    const int j1 = std::min(
        g.size.y() - 1, static_cast<int>(std::ceil((hi_y - jitter_y - g.origin.y()) / g.spacing)));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2f q(g.origin.x() + g.spacing * i + jitter_x,
                                g.origin.y() + g.spacing * j + jitter_y);
        // Barycentric in the xy projection.
        const Eigen::Vector2f ab = b.head<2>() - a.head<2>(), ac = c.head<2>() - a.head<2>();
        const Eigen::Vector2f aq = q - a.head<2>();
        const float det = ab.x() * ac.y() - ab.y() * ac.x();
        if (std::abs(det) < 1e-12f) continue;
        const float s = (aq.x() * ac.y() - aq.y() * ac.x()) / det;
        const float u = (ab.x() * aq.y() - ab.y() * aq.x()) / det;
        if (s < 0 || u < 0 || s + u > 1) continue;
        crossings[static_cast<size_t>(j) * g.size.x() + i].push_back(a.z() + s * (b.z() - a.z()) +
                                                                     u * (c.z() - a.z()));
      }
    }
  }
  for (int j = 0; j < g.size.y(); ++j) {
    for (int i = 0; i < g.size.x(); ++i) {
      std::vector<float>& z = crossings[static_cast<size_t>(j) * g.size.x() + i];
      std::sort(z.begin(), z.end());
      for (int k = 0; k < g.size.z(); ++k) {
        const float pz = g.origin.z() + g.spacing * k;
        const auto above = z.end() - std::upper_bound(z.begin(), z.end(), pz);
        inside[g.Index(i, j, k)] = above % 2 == 1;
      }
    }
  }
  return inside;
}

// A slice of the volume: grey = inside by the default, white = outside, red = carved by the
// variant though inside the truth, green = carved and outside the truth, blue = cloud points
// within half a spacing of the plane, dark outline = the truth's inside.
void WriteSlice(const std::string& path, const mesh::ScalarGrid& base, const mesh::ScalarGrid& var,
                const std::vector<uint8_t>& inside, const std::vector<fusion::FusedPoint>& cloud,
                int axis, int at) {
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  constexpr int kScale = 4;
  eval::Canvas c(base.size[a] * kScale, base.size[b] * kScale, eval::Rgb{255, 255, 255});
  for (int y = 0; y < base.size[b]; ++y) {
    for (int x = 0; x < base.size[a]; ++x) {
      Eigen::Vector3i q;
      q[axis] = at;
      q[a] = x;
      q[b] = y;
      const size_t i = base.Index(q.x(), q.y(), q.z());
      eval::Rgb col{255, 255, 255};
      const bool carved = base.values[i] < 0 && var.values[i] > 0;
      const bool added = base.values[i] > 0 && var.values[i] < 0;
      if (carved) {
        col = inside[i] ? eval::Rgb{230, 30, 30} : eval::Rgb{40, 200, 40};
      } else if (added) {
        col = eval::Rgb{200, 120, 0};
      } else if (var.values[i] < 0) {
        col = inside[i] ? eval::Rgb{120, 120, 120} : eval::Rgb{190, 190, 190};
      } else if (inside[i]) {
        col = eval::Rgb{250, 200, 200};
      }
      for (int dy = 0; dy < kScale; ++dy) {
        for (int dx = 0; dx < kScale; ++dx)
          c.Set(x * kScale + dx, (base.size[b] - 1 - y) * kScale + dy, col);
      }
    }
  }
  for (const fusion::FusedPoint& p : cloud) {
    const Eigen::Vector3f g = (p.p_O - base.origin) / base.spacing;
    if (std::abs(g[axis] - static_cast<float>(at)) > 0.5f) continue;
    const int x = static_cast<int>(std::lround(g[a] * kScale));
    const int y = static_cast<int>(std::lround((base.size[b] - 1 - g[b]) * kScale));
    c.Set(x, y, eval::Rgb{0, 0, 255});
    c.Set(x + 1, y, eval::Rgb{0, 0, 255});
  }
  image::WritePngRgb(path, c.image());
}

}  // namespace

int main(int argc, char** argv) {
  bus::KeepLargeBuffersInHeap();
  std::string object, planner = "fixed", cache, slices;
  uint64_t seed = 1;
  std::vector<std::string> variants;
  CLI::App app{"One episode's final mesh made again under variants of the meshing options",
               "aurora-bench-meshing_options"};
  app.add_option("--object", object, "a built-in object or a mesh file")->required();
  app.add_option("--planner", planner, "the planner")->capture_default_str();
  app.add_option("--seed", seed, "the scene's seed")->capture_default_str();
  app.add_option("--cache", cache, "where the episode's evidence is kept")->required();
  app.add_option("--variant", variants, "NAME=MeshingOptions text");
  app.add_option("--slices", slices, "write slice PNGs of each variant here");
  if (const auto code = tools::ParseFlags(app, argc, argv)) return *code;
  try {
    std::filesystem::create_directories(cache);
    const std::string record = cache + "/record.bin";
    Evidence e;
    if (std::filesystem::exists(record)) {
      e = Load(record);
    } else {
      const auto t0 = std::chrono::steady_clock::now();
      e = RunAndKeep(object, planner, seed, cache);
      Save(record, e);
      std::printf("episode %s %s seed %llu: %.1f s\n", object.c_str(), planner.c_str(),
                  static_cast<unsigned long long>(seed),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::vector<Eigen::Vector3f> points;
    for (const fusion::FusedPoint& p : e.cloud) points.push_back(p.p_O);
    const Eigen::Isometry3f X = e.X_OtrueO.cast<float>();
    std::vector<Eigen::Vector3f> aligned;
    for (const Eigen::Vector3f& p : points) aligned.push_back(X * p);
    const auto pcd = eval::PointCloudFScores(aligned, e.truth, 10000, 1);
    std::printf("%s %s seed %llu: %zu points, %zu keyframes, PCD F@2/5/10 %.3f/%.3f/%.3f\n",
                object.c_str(), planner.c_str(), static_cast<unsigned long long>(seed),
                e.cloud.size(), e.keyframes.size(), pcd[0].f, pcd[1].f, pcd[2].f);
    variants.insert(variants.begin(), "default=");
    nlohmann::ordered_json out;
    out["object"] = object;
    out["pcd_f5"] = pcd[1].f;
    mesh::ScalarGrid base;
    std::vector<uint8_t> inside;
    const Eigen::AlignedBox3f box = fusion::ObservedBox(e.cloud);
    for (const std::string& v : variants) {
      const size_t eq = v.find('=');
      if (eq == std::string::npos) throw std::invalid_argument("--variant " + v + ": no NAME=");
      const std::string name = v.substr(0, eq);
      config::MeshingOptions options;
      config::ParseConfigText(v.substr(eq + 1), "--variant " + name, &options);
      const fusion::MeshResult m = fusion::ExtractMesh(e.cloud, e.keyframes, options);
      const auto f = eval::MeshFScores(eval::MovedMesh(e.X_OtrueO, m.mesh), e.truth, 10000, 2);
      const eval::MeshQuality q = eval::AssessMesh(m.mesh, points);
      fusion::VolumeStats st;
      const mesh::ScalarGrid grid = fusion::FuseVolume(
          e.keyframes, box, options.volume().voxel_size_m(), options.volume(), &st, &e.cloud);
      if (base.values.empty()) {
        base = grid;
        inside = InsideTruth(base, e);
      }
      int carved = 0, carved_inside = 0;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      if (grid.values.size() == base.values.size()) {
        for (size_t i = 0; i < grid.values.size(); ++i) {
          if (base.values[i] < 0 && grid.values[i] > 0) {
            ++carved;
            if (inside[i]) {
              ++carved_inside;
              const int k =
                  static_cast<int>(i / (static_cast<size_t>(grid.size.x()) * grid.size.y()));
              const size_t r = i % (static_cast<size_t>(grid.size.x()) * grid.size.y());
              sum += Eigen::Vector3d(static_cast<double>(r % grid.size.x()),
                                     static_cast<double>(r / grid.size.x()), k);
            }
          }
        }
      }
      std::printf(
          "%-12s Mesh F@2/5/10 %.3f/%.3f/%.3f  closed %d manifold %d self-int %d  farthest %.1f mm "
          " "
          "%.2f s  %zu tris  unobserved %d carved(opt) %d  turned outside %d (inside truth %d)\n",
          name.c_str(), f[0].f, f[1].f, f[2].f, q.checks.closed, q.checks.manifold,
          q.checks.self_intersections, 1e3 * q.max_distance_from_cloud_m, m.seconds,
          m.mesh.triangles.size(), st.unobserved, st.unobserved_carved, carved, carved_inside);
      if (name == "default" && e.fusion_mesh_triangles != m.mesh.triangles.size()) {
        std::printf("  (fusion's own mesh had %zu triangles: not the same evidence)\n",
                    e.fusion_mesh_triangles);
      }
      if (!slices.empty() && carved_inside > 0) {
        std::filesystem::create_directories(slices);
        const Eigen::Vector3d c = sum / carved_inside;
        for (int axis = 0; axis < 3; ++axis) {
          WriteSlice(slices + "/" + name + "-" + "xyz"[axis] + ".png", base, grid, inside, e.cloud,
                     axis, static_cast<int>(std::lround(c[axis])));
        }
        std::printf("  slices through grid point (%.0f, %.0f, %.0f) of (%d, %d, %d)\n", c.x(),
                    c.y(), c.z(), grid.size.x(), grid.size.y(), grid.size.z());
      }
      out[name] = {{"f2", f[0].f},
                   {"f5", f[1].f},
                   {"f10", f[2].f},
                   {"closed", q.checks.closed},
                   {"self_intersections", q.checks.self_intersections},
                   {"farthest_mm", 1e3 * q.max_distance_from_cloud_m},
                   {"seconds", m.seconds},
                   {"turned_outside", carved},
                   {"turned_outside_inside_truth", carved_inside}};
    }
    std::printf("%s\n", out.dump().c_str());
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "aurora-bench-meshing_options: %s\n", ex.what());
    return 1;
  }
  return 0;
}
