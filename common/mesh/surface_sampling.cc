#include "common/mesh/surface_sampling.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

namespace aurora::mesh {
namespace {

// A uniform double in [0, 1) from the top 53 bits: unlike std::uniform_real_distribution,
// the same on every standard library, so samples are reproducible across platforms.
double Uniform01(std::mt19937_64* rng) { return static_cast<double>((*rng)() >> 11) * 0x1.0p-53; }

}  // namespace

std::vector<Eigen::Vector3f> SampleSurface(const TriangleMesh& mesh, int count, uint64_t seed,
                                           std::vector<Eigen::Vector3f>* normals) {
  std::vector<Eigen::Vector3f> points;
  if (normals != nullptr) normals->clear();
  if (count <= 0) return points;

  // Cumulative triangle areas (×2, it does not matter for the choice): a triangle is picked
  // with probability proportional to its area.
  std::vector<double> cumulative(mesh.triangles.size());
  double total = 0;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    total += (mesh.vertices[t[1]].cast<double>() - a)
                 .cross(mesh.vertices[t[2]].cast<double>() - a)
                 .norm();
    cumulative[i] = total;
  }
  if (!(total > 0)) throw MeshError("SampleSurface: the mesh has no surface area");

  std::mt19937_64 rng(seed);
  points.reserve(count);
  if (normals != nullptr) normals->reserve(count);
  for (int k = 0; k < count; ++k) {
    const double pick = Uniform01(&rng) * total;
    const size_t i = std::min<size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
        cumulative.size() - 1);
    const Eigen::Vector3i& t = mesh.triangles[i];
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    // Uniform in the triangle: sqrt(r1) makes the density uniform along the a→(b, c) axis.
    const double s = std::sqrt(Uniform01(&rng));
    const double r2 = Uniform01(&rng);
    points.push_back(((1 - s) * a + s * (1 - r2) * b + s * r2 * c).cast<float>());
    if (normals != nullptr) normals->push_back((b - a).cross(c - a).normalized().cast<float>());
  }
  return points;
}

}  // namespace aurora::mesh
