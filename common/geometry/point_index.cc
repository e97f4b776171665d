#include "common/geometry/point_index.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

namespace aurora::geometry {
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
                                                   PointSet, 3, uint32_t>;

// The nearest point within a radius: nanoflann prunes by worstDist(), which starts at the cap.
class CappedNearest {
 public:
  using DistanceType = float;
  using IndexType = uint32_t;
  explicit CappedNearest(float cap_squared) : d2_(cap_squared) {}
  bool full() const { return true; }
  bool addPoint(float d2, uint32_t) {
    if (d2 < d2_) d2_ = d2;
    return true;
  }
  float worstDist() const { return d2_; }
  float squared_distance() const { return d2_; }

 private:
  float d2_;
};

}  // namespace

struct PointIndex::Tree {
  explicit Tree(const std::vector<Eigen::Vector3f>* points)
      : set{points}, index(3, set, nanoflann::KDTreeSingleIndexAdaptorParams(24)) {
    if (!points->empty()) index.buildIndex();
  }
  PointSet set;
  KdTree index;
};

PointIndex::PointIndex(const std::vector<Eigen::Vector3f>* points)
    : points_(points), tree_(std::make_unique<Tree>(points)) {}

PointIndex::~PointIndex() = default;

float PointIndex::NearestSquaredDistance(const Eigen::Vector3f& q) const {
  if (points_->empty()) return std::numeric_limits<float>::infinity();
  uint32_t index = 0;
  float d2 = 0;
  nanoflann::KNNResultSet<float, uint32_t> result(1);
  result.init(&index, &d2);
  tree_->index.findNeighbors(result, q.data(), nanoflann::SearchParams());
  return d2;
}

float PointIndex::NearestDistance(const Eigen::Vector3f& q) const {
  return std::sqrt(NearestSquaredDistance(q));
}

float PointIndex::NearestDistanceCapped(const Eigen::Vector3f& q, float cap) const {
  if (points_->empty()) return cap;
  CappedNearest result(cap * cap);
  tree_->index.findNeighbors(result, q.data(), nanoflann::SearchParams());
  return std::min(cap, std::sqrt(result.squared_distance()));
}

void PointIndex::KNearest(const Eigen::Vector3f& q, size_t k, std::vector<uint32_t>* indices,
                          std::vector<float>* squared_distances) const {
  k = std::min(k, points_->size());
  indices->resize(k);
  squared_distances->resize(k);
  if (k == 0) return;
  nanoflann::KNNResultSet<float, uint32_t> result(k);
  result.init(indices->data(), squared_distances->data());
  tree_->index.findNeighbors(result, q.data(), nanoflann::SearchParams());
  indices->resize(result.size());
  squared_distances->resize(result.size());
}

}  // namespace aurora::geometry
