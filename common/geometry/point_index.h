#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace aurora::geometry {

// A KD-tree (nanoflann) over a point set: the planner's and the metrics' nearest-neighbour
// queries. The points must outlive the index and stay unchanged.
class PointIndex {
 public:
  explicit PointIndex(const std::vector<Eigen::Vector3f>* points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  size_t size() const { return points_->size(); }

  // Distance from `q` to the nearest point; infinity for an empty set.
  float NearestDistance(const Eigen::Vector3f& q) const;
  // Its square, as the tree computes it (infinity for an empty set).
  float NearestSquaredDistance(const Eigen::Vector3f& q) const;
  // min(that distance, `cap`): the search prunes everything beyond `cap`, so far queries are
  // cheap. Exact whenever the result is below `cap`.
  float NearestDistanceCapped(const Eigen::Vector3f& q, float cap) const;

  // The `k` nearest points (fewer when the set is smaller), nearest first: indices and
  // squared distances.
  void KNearest(const Eigen::Vector3f& q, size_t k, std::vector<uint32_t>* indices,
                std::vector<float>* squared_distances) const;

 private:
  struct Tree;
  const std::vector<Eigen::Vector3f>* points_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace aurora::geometry
