#include "common/wire/cloud_wire.h"

namespace aurora::wire {
namespace {

std::vector<Eigen::Vector3f> Rows(const std::vector<std::vector<float>>& rows) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(rows.size());
  for (const std::vector<float>& r : rows) out.emplace_back(r[0], r[1], r[2]);
  return out;
}

}  // namespace

std::vector<Eigen::Vector3f> PointsFromLcm(const aurora::point_cloud_t& cloud) {
  return Rows(cloud.p_m);
}

std::vector<Eigen::Vector3f> ViewDirsFromLcm(const aurora::point_cloud_t& cloud) {
  return Rows(cloud.view_dir);
}

mesh::TriangleMesh FromLcm(const aurora::mesh_t& msg) {
  mesh::TriangleMesh out;
  out.vertices = Rows(msg.vertex_m);
  out.triangles.reserve(msg.triangle.size());
  for (const std::vector<int32_t>& t : msg.triangle) out.triangles.emplace_back(t[0], t[1], t[2]);
  return out;
}

aurora::mesh_t ToLcm(const mesh::TriangleMesh& mesh, int64_t utime) {
  aurora::mesh_t msg{};
  msg.utime = utime;
  msg.num_vertices = static_cast<int32_t>(mesh.vertices.size());
  msg.vertex_m.reserve(mesh.vertices.size());
  for (const Eigen::Vector3f& v : mesh.vertices) msg.vertex_m.push_back({v.x(), v.y(), v.z()});
  msg.num_triangles = static_cast<int32_t>(mesh.triangles.size());
  msg.triangle.reserve(mesh.triangles.size());
  for (const Eigen::Vector3i& t : mesh.triangles) msg.triangle.push_back({t.x(), t.y(), t.z()});
  return msg;
}

}  // namespace aurora::wire
