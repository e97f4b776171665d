#include "eval/metrics.h"

#include <nanoflann.hpp>

#include <cmath>
#include <numeric>

#include "common/mesh/surface_sampling.h"

namespace aurora::eval {
namespace {

// nanoflann's view of a point vector.
struct PointSet {
  const std::vector<Eigen::Vector3f>* points;
  size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return (*points)[i][static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointSet>,
                                                   PointSet, 3, size_t>;

}  // namespace

std::vector<double> NearestDistances(const std::vector<Eigen::Vector3f>& query,
                                     const std::vector<Eigen::Vector3f>& reference) {
  std::vector<double> out(query.size(), std::numeric_limits<double>::infinity());
  if (reference.empty()) return out;
  const PointSet set{&reference};
  KdTree tree(3, set, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();
  for (size_t i = 0; i < query.size(); ++i) {
    size_t index = 0;
    float d2 = 0;
    nanoflann::KNNResultSet<float, size_t> result(1);
    result.init(&index, &d2);
    tree.findNeighbors(result, query[i].data(), nanoflann::SearchParams());
    out[i] = std::sqrt(static_cast<double>(d2));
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
