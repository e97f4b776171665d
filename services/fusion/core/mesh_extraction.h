#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "common/mesh/triangle_mesh.h"
#include "services/fusion/core/fusion.h"
#include "services/fusion/proto/fusion_options.pb.h"

namespace aurora::fusion {

struct MeshResult {
  mesh::TriangleMesh mesh;
  bool closed = false;  // every edge shared by exactly two triangles
  double seconds = 0;
  // Why this mesh came from the fallback (Poisson on the cloud) and not the method asked
  // for; "" when it did not.
  std::string fallback;
};

// The free-space volume of a cloud that has a surface holds nothing inside: every view
// carved what another saw (e.g. poses far off). The cloud itself may still be meshable.
class EmptyVolumeError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// The mesh of method `options.method()`: ExtractVolumeMesh (the default) at `voxel_size_m`
// (0: options.volume().voxel_size_m(); the timeline passes its coarser spacing), or
// ExtractPoissonMesh. When the volume holds nothing inside (EmptyVolumeError) and
// options.poisson_fallback() is set, the mesh is ExtractPoissonMesh's, and `fallback` says why.
// @throws std::invalid_argument for a cloud with no surface (or no fallback).
MeshResult ExtractMesh(const std::vector<FusedPoint>& cloud,
                       const std::vector<DepthKeyframe>& keyframes,
                       const config::MeshingOptions& options, double voxel_size_m = 0);

// The zero level set of the free-space volume (FuseVolume over the cloud's box) by marching
// tetrahedra: closed, manifold and without self-intersection by construction. Noise: each
// grid value is the mean of every keyframe's signed distance there (~20 views of a point),
// so the 1.8 mm depth noise shrinks by about sqrt(20); the normals are the volume's gradient,
// the same on both sides of every edge (consistent by construction) and facing what the
// cameras saw through. Components with under 1 % of the largest one's triangles (specks of
// noise in free space) are dropped; each component is closed, so the rest is too.
// @throws std::invalid_argument for a cloud with no surface, EmptyVolumeError for a volume
// that holds nothing.
MeshResult ExtractVolumeMesh(const std::vector<FusedPoint>& cloud,
                             const std::vector<DepthKeyframe>& keyframes,
                             const config::VolumeOptions& options, double voxel_size_m);

// The mesh before issue 11, kept selectable (method: POISSON): normals by PCA over the k
// nearest neighbours, oriented by each point's viewing direction (the side the camera saw),
// then screened Poisson reconstruction (Open3D's, Kazhdan & Hoppe 2013), single-threaded.
// With trim_density_quantile > 0, the vertices whose Poisson density is in that lowest
// quantile (far from any sample) are removed — which opens the surface where nothing was
// seen, so the default keeps the mesh closed. @throws std::invalid_argument for a cloud too
// small to mesh.
MeshResult ExtractPoissonMesh(const std::vector<FusedPoint>& cloud,
                              const config::MeshingOptions& options);

// @throws std::invalid_argument, saying why, for a cloud that spans no surface: empty, fewer
// than 3 points, or all on one line.
void CheckHasSurface(const std::vector<FusedPoint>& cloud);

}  // namespace aurora::fusion
