#include "common/geometry/point_index.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace aurora::geometry {
namespace {

std::vector<Eigen::Vector3f> RandomPoints(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-0.05f, 0.05f);
  std::vector<Eigen::Vector3f> out(n);
  for (auto& p : out) p = Eigen::Vector3f(u(rng), u(rng), u(rng));
  return out;
}

TEST(PointIndexTest, NearestAndKNearestAgreeWithBruteForce) {
  const std::vector<Eigen::Vector3f> points = RandomPoints(2000, 1);
  const std::vector<Eigen::Vector3f> queries = RandomPoints(200, 2);
  PointIndex dut(&points);
  ASSERT_EQ(dut.size(), points.size());
  ASSERT_EQ(queries.size(), 200u);
  for (const Eigen::Vector3f& q : queries) {
    std::vector<std::pair<float, uint32_t>> all;
    for (uint32_t i = 0; i < points.size(); ++i) all.emplace_back((points[i] - q).squaredNorm(), i);
    std::sort(all.begin(), all.end());
    EXPECT_NEAR(dut.NearestSquaredDistance(q), all[0].first, 1e-9f);
    EXPECT_NEAR(dut.NearestDistance(q), std::sqrt(all[0].first), 1e-6f);
    std::vector<uint32_t> idx;
    std::vector<float> d2;
    dut.KNearest(q, 5, &idx, &d2);
    ASSERT_EQ(idx.size(), 5u);
    ASSERT_EQ(d2.size(), 5u);
    for (int k = 0; k < 5; ++k) EXPECT_NEAR(d2[k], all[k].first, 1e-9f) << k;
  }
}

TEST(PointIndexTest, TheCapPrunesFarQueriesAndIsExactBelowIt) {
  const std::vector<Eigen::Vector3f> points = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 0)};
  PointIndex dut(&points);
  EXPECT_FLOAT_EQ(dut.NearestDistanceCapped(Eigen::Vector3f(0.1f, 0, 0), 0.5f), 0.1f);
  EXPECT_FLOAT_EQ(dut.NearestDistanceCapped(Eigen::Vector3f(0.5f, 3, 0), 0.5f), 0.5f);
  std::vector<uint32_t> idx;
  std::vector<float> d2;
  dut.KNearest(Eigen::Vector3f(0.9f, 0, 0), 10, &idx, &d2);  // fewer points than asked
  ASSERT_EQ(idx.size(), 2u);
  EXPECT_EQ(idx[0], 1u);
}

TEST(PointIndexTest, AnEmptySetIsInfinitelyFar) {
  const std::vector<Eigen::Vector3f> none;
  PointIndex dut(&none);
  EXPECT_EQ(dut.size(), 0u);
  EXPECT_EQ(dut.NearestDistance(Eigen::Vector3f::Zero()), std::numeric_limits<float>::infinity());
}

}  // namespace
}  // namespace aurora::geometry
