#include "eval/mesh_report.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "common/geometry/point_index.h"
#include "common/mesh/triangle_mesh.h"
#include "common/wire/cloud_wire.h"
#include "services/fusion/core/mesh_extraction.h"
#include "services/fusion/fusion_service.h"

namespace aurora::eval {
namespace {

using Json = nlohmann::ordered_json;

Json Number(double v) {
  if (!std::isfinite(v)) return Json();
  char b[32];
  std::snprintf(b, sizeof(b), "%.6g", v);
  return std::strtod(b, nullptr);
}

std::vector<fusion::FusedPoint> AsFused(const std::vector<Eigen::Vector3f>& points) {
  std::vector<fusion::FusedPoint> out(points.size());
  for (size_t i = 0; i < points.size(); ++i) out[i].p_O = points[i];
  return out;
}

std::vector<fusion::FusedPoint> AsFused(const aurora::point_cloud_t& cloud) {
  std::vector<fusion::FusedPoint> out = AsFused(wire::PointsFromLcm(cloud));
  if (cloud.num_view_dirs != cloud.num_points) return out;
  const std::vector<Eigen::Vector3f> view_dirs = wire::ViewDirsFromLcm(cloud);
  for (size_t i = 0; i < out.size(); ++i) out[i].view_dir_O = view_dirs[i];
  return out;
}

Json QualityJson(const MeshQuality& q) {
  const mesh::MeshChecks& c = q.checks;
  return Json{{"closed", c.closed},
              {"manifold", c.manifold},
              {"self_intersections", c.self_intersections},
              {"boundary_edges", c.boundary_edges},
              {"nonmanifold_edges", c.nonmanifold_edges},
              {"nonmanifold_vertices", c.nonmanifold_vertices},
              {"degenerate_triangles", c.degenerate_triangles},
              {"components", c.components},
              {"vertices", c.vertices},
              {"triangles", c.triangles},
              {"max_distance_from_cloud_mm", Number(1e3 * q.max_distance_from_cloud_m)},
              {"area_beyond_5mm", Number(q.area_beyond_5mm)}};
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

bool HasSurfaceArea(const mesh::TriangleMesh& m) {
  return !m.triangles.empty() && mesh::ComputeStats(m).area_m2 > 0;
}

MeshQuality AssessMesh(const mesh::TriangleMesh& m, const std::vector<Eigen::Vector3f>& cloud) {
  MeshQuality q;
  q.checks = mesh::CheckMesh(m);
  if (m.triangles.empty() || cloud.empty()) return q;
  const geometry::PointIndex index(&cloud);
  double worst = 0;
  for (const Eigen::Vector3f& v : m.vertices)
    worst = std::max<double>(worst, index.NearestDistance(v));
  q.max_distance_from_cloud_m = worst;
  double area = 0, beyond = 0;
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3f &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const double ta = 0.5 * (b - a).cross(c - a).norm();
    area += ta;
    if (index.NearestDistanceCapped((a + b + c) / 3.0f, 0.01f) > 0.005f) beyond += ta;
  }
  q.area_beyond_5mm = area > 0 ? beyond / area : 0.0;
  return q;
}

mesh::TriangleMesh MovedMesh(const Eigen::Isometry3d& X, mesh::TriangleMesh mesh) {
  const Eigen::Isometry3f Xf = X.cast<float>();
  for (Eigen::Vector3f& v : mesh.vertices) v = Xf * v;
  return mesh;
}

MeshEvaluation EvaluateMeshes(const EpisodeRecord& r, const config::MeshingOptions& options,
                              bool compare_poisson, const Eigen::Isometry3d& X_OtrueO) {
  MeshEvaluation e;
  const mesh::TriangleMesh final_mesh = wire::FromLcm(r.mesh);
  const std::vector<Eigen::Vector3f> cloud = wire::PointsFromLcm(r.cloud);
  e.has_mesh = HasSurfaceArea(final_mesh);
  if (!final_mesh.triangles.empty() && !e.has_mesh) {
    e.no_mesh_reason = "fusion's mesh has " + std::to_string(final_mesh.triangles.size()) +
                       " triangle(s) but no surface area (all degenerate)";
  } else if (!e.has_mesh) {
    try {
      fusion::CheckHasSurface(AsFused(cloud));
      if (!r.finished) {
        e.no_mesh_reason =
            "no mesh came (the episode did not end with a STOP in time, or fusion could not mesh)";
      } else if (r.fusion_no_mesh.empty()) {
        e.no_mesh_reason = "fusion sent an empty mesh";
      } else {
        e.no_mesh_reason = "fusion sent an empty mesh: " +
                           r.fusion_no_mesh.substr(std::string(fusion::kNoMeshStatusPrefix).size());
      }
    } catch (const std::invalid_argument& ex) {
      e.no_mesh_reason = ex.what();
    }
  }
  if (e.has_mesh) e.fallback = r.fusion_mesh_fallback;
  e.final_mesh = AssessMesh(final_mesh, cloud);

  // The timeline: keyframes in utime order; at each second those up to it.
  std::vector<const fusion::DepthKeyframe*> by_time;
  for (const fusion::DepthKeyframe& kf : r.keyframe_data) by_time.push_back(&kf);
  std::stable_sort(by_time.begin(), by_time.end(),
                   [](const auto* a, const auto* b) { return a->utime < b->utime; });
  std::vector<fusion::DepthKeyframe> upto;
  size_t next = 0;
  for (size_t k = 0; k < r.cloud_at_second.size(); ++k) {
    const int64_t at = r.start_utime + static_cast<int64_t>(k) * 1000000;
    while (next < by_time.size() && by_time[next]->utime <= at) upto.push_back(*by_time[next++]);
    double f5 = std::numeric_limits<double>::quiet_NaN();
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const fusion::MeshResult m =
          fusion::ExtractVolumeMesh(AsFused(r.cloud_at_second[k]), upto, options.volume(),
                                    options.volume().timeline_voxel_size_m());
      e.timeline_mesh_ms.push_back(
          1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      f5 = MeshFScores(MovedMesh(X_OtrueO, m.mesh), r.truth.mesh, 4000, 5)[1].f;
    } catch (const std::invalid_argument&) {
      // No surface yet (no keyframe, or too few points): no timeline mesh at this second.
    } catch (const mesh::MeshError&) {
      // A mesh without surface area: nothing to sample, no score at this second.
    }
    e.f5_mesh_at_second.push_back(f5);
  }

  if (compare_poisson) {
    try {
      const fusion::MeshResult p = fusion::ExtractPoissonMesh(AsFused(r.cloud), options);
      e.has_poisson = true;
      e.poisson_ms = 1e3 * p.seconds;
      e.poisson_fscore = MeshFScores(MovedMesh(X_OtrueO, p.mesh), r.truth.mesh, 10000, 2);
      e.poisson = AssessMesh(p.mesh, cloud);
    } catch (const std::invalid_argument&) {
      e.has_poisson = false;
    }
  }
  return e;
}

Json MeshTimingsJson(const MeshEvaluation& e) {
  double worst = 0;
  for (double ms : e.timeline_mesh_ms) worst = std::max(worst, ms);
  return Json{{"timeline_mesh_median", Number(Median(e.timeline_mesh_ms))},
              {"timeline_mesh_max", e.timeline_mesh_ms.empty() ? Json() : Number(worst)}};
}

Json MeshChecksJson(const EpisodeRecord&, const MeshEvaluation& e) {
  Json j;
  j["has_mesh"] = e.has_mesh;
  if (!e.has_mesh) j["no_mesh_reason"] = e.no_mesh_reason;
  if (!e.fallback.empty()) j["fallback"] = e.fallback;
  j["final"] = QualityJson(e.final_mesh);
  j["timeline_meshes"] = e.timeline_mesh_ms.size();
  if (e.has_poisson) {
    Json p = QualityJson(e.poisson);
    auto round4 = [](double v) { return std::round(v * 1e4) / 1e4; };
    p["mesh_fscore"] = Json{{"2mm", round4(e.poisson_fscore[0].f)},
                            {"5mm", round4(e.poisson_fscore[1].f)},
                            {"10mm", round4(e.poisson_fscore[2].f)}};
    p["meshing_ms"] = Number(e.poisson_ms);
    j["poisson_same_cloud"] = p;
  }
  return j;
}

std::vector<Eigen::Matrix<uint8_t, 3, 1>> VertexColors(const mesh::TriangleMesh& m,
                                                       const aurora::point_cloud_t& cloud) {
  std::vector<Eigen::Matrix<uint8_t, 3, 1>> colors(m.vertices.size(),
                                                   Eigen::Matrix<uint8_t, 3, 1>(160, 160, 160));
  if (cloud.num_colors != cloud.num_points || cloud.num_points == 0) return colors;
  const std::vector<Eigen::Vector3f> points = wire::PointsFromLcm(cloud);
  const geometry::PointIndex index(&points);
  std::vector<uint32_t> nearest;
  std::vector<float> d2;
  for (size_t v = 0; v < m.vertices.size(); ++v) {
    index.KNearest(m.vertices[v], 1, &nearest, &d2);
    if (nearest.empty()) continue;
    const auto& c = cloud.rgb[nearest[0]];
    colors[v] = {c[0], c[1], c[2]};
  }
  return colors;
}

void SaveColoredPly(const std::string& path, const mesh::TriangleMesh& m,
                    const std::vector<Eigen::Matrix<uint8_t, 3, 1>>& colors) {
  std::ofstream f(path, std::ios::binary);
  f << "ply\nformat binary_little_endian 1.0\nelement vertex " << m.vertices.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
       "property uchar green\nproperty uchar blue\nelement face "
    << m.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (size_t v = 0; v < m.vertices.size(); ++v) {
    f.write(reinterpret_cast<const char*>(m.vertices[v].data()), 3 * sizeof(float));
    const Eigen::Matrix<uint8_t, 3, 1> c =
        v < colors.size() ? colors[v] : Eigen::Matrix<uint8_t, 3, 1>(160, 160, 160);
    f.write(reinterpret_cast<const char*>(c.data()), 3);
  }
  for (const Eigen::Vector3i& t : m.triangles) {
    const uint8_t three = 3;
    f.write(reinterpret_cast<const char*>(&three), 1);
    f.write(reinterpret_cast<const char*>(t.data()), 3 * sizeof(int));
  }
  if (!f) throw std::runtime_error(path + ": cannot write the mesh");
}

}  // namespace aurora::eval
