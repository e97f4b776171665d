#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/geometry/point_index.h"
#include "common/mesh/surface_sampling.h"

namespace aurora::eval {

std::vector<double> NearestDistances(const std::vector<Eigen::Vector3f>& query,
                                     const std::vector<Eigen::Vector3f>& reference) {
  std::vector<double> out(query.size(), std::numeric_limits<double>::infinity());
  if (reference.empty()) return out;
  const geometry::PointIndex index(&reference);
  for (size_t i = 0; i < query.size(); ++i) {
    out[i] = std::sqrt(static_cast<double>(index.NearestSquaredDistance(query[i])));
  }
  return out;
}

std::vector<FScore> FScores(const std::vector<Eigen::Vector3f>& reconstruction,
                            const std::vector<Eigen::Vector3f>& truth,
                            const std::vector<double>& tolerances_m) {
  const std::vector<double> to_truth = NearestDistances(reconstruction, truth);
  const std::vector<double> to_recon = NearestDistances(truth, reconstruction);
  std::vector<FScore> out;
  for (double tau : tolerances_m) {
    FScore s;
    s.tolerance_m = tau;
    const auto within = [tau](const std::vector<double>& d) {
      return d.empty() ? 0.0
                       : static_cast<double>(std::count_if(d.begin(), d.end(),
                                                           [tau](double x) { return x < tau; })) /
                             d.size();
    };
    s.precision = within(to_truth);
    s.recall = within(to_recon);
    s.f = s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0;
    out.push_back(s);
  }
  return out;
}

std::vector<FScore> PointCloudFScores(const std::vector<Eigen::Vector3f>& cloud,
                                      const mesh::TriangleMesh& truth, int samples, uint64_t seed) {
  return FScores(cloud, mesh::SampleSurface(truth, samples, seed));
}

std::vector<FScore> MeshFScores(const mesh::TriangleMesh& reconstruction,
                                const mesh::TriangleMesh& truth, int samples, uint64_t seed) {
  return FScores(mesh::SampleSurface(reconstruction, samples, seed),
                 mesh::SampleSurface(truth, samples, seed + 1));
}

double FAuc(const std::vector<double>& f5) {
  if (f5.empty()) return 0;
  return std::accumulate(f5.begin(), f5.end(), 0.0) / f5.size();
}

}  // namespace aurora::eval
