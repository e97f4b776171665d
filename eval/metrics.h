#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "common/mesh/triangle_mesh.h"

namespace aurora::eval {

// The tolerances of the paper's tables: 2, 5 and 10 mm.
inline constexpr std::array<double, 3> kTolerances_m = {0.002, 0.005, 0.010};

struct FScore {
  double tolerance_m = 0;
  double precision = 0;  // share of reconstruction samples within tolerance of the truth
  double recall = 0;     // share of truth samples within tolerance of the reconstruction
  double f = 0;          // harmonic mean (0 when both are 0)
};

// Nearest-neighbour distances from every query point to `reference` (a KD-tree, nanoflann).
std::vector<double> NearestDistances(const std::vector<Eigen::Vector3f>& query,
                                     const std::vector<Eigen::Vector3f>& reference);

// F@tau of `reconstruction` against `truth` for each tolerance (DESIGN.md §7). Both sets in
// one frame (the caller aligns them: first-frame alignment, no ICP).
std::vector<FScore> FScores(const std::vector<Eigen::Vector3f>& reconstruction,
                            const std::vector<Eigen::Vector3f>& truth,
                            const std::vector<double>& tolerances_m = {kTolerances_m.begin(),
                                                                       kTolerances_m.end()});

// PCD-PCD: the cloud against `samples` points sampled uniformly on the true surface.
std::vector<FScore> PointCloudFScores(const std::vector<Eigen::Vector3f>& cloud,
                                      const mesh::TriangleMesh& truth, int samples, uint64_t seed);

// Mesh-Mesh: the same number of uniform samples on both meshes.
std::vector<FScore> MeshFScores(const mesh::TriangleMesh& reconstruction,
                                const mesh::TriangleMesh& truth, int samples, uint64_t seed);

// Area under F@5 over time, divided by the budget: the mean of F@5 sampled at fixed times.
double FAuc(const std::vector<double>& f5_at_fixed_times);

}  // namespace aurora::eval
