#include "services/fusion/core/fusion.h"

#include <algorithm>
#include <cmath>

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace aurora::fusion {
namespace {

constexpr int kKeyBits = 21;  // per axis: +-2^20 voxels
constexpr int64_t kKeyOffset = int64_t{1} << (kKeyBits - 1);

}  // namespace

Fusion::Fusion(const config::FusionOptions& options) : options_(options) {}

int64_t Fusion::Key(const Eigen::Vector3f& p) const {
  const double s = options_.voxel_size_m();
  int64_t key = 0;
  for (int k = 0; k < 3; ++k) {
    const int64_t i = static_cast<int64_t>(std::floor(p[k] / s)) + kKeyOffset;
    key = (key << kKeyBits) | (std::clamp<int64_t>(i, 0, (int64_t{1} << kKeyBits) - 1));
  }
  return key;
}

int Fusion::Integrate(const DepthKeyframe& kf) {
  const int w = kf.width, h = kf.height;
  const Eigen::Isometry3d X_OC = kf.X_CO.inverse();
  const Eigen::Vector3f c_O = X_OC.translation().cast<float>();  // camera centre in O
  const Eigen::Matrix3f R_OC = X_OC.linear().cast<float>();
  const double edge_m = options_.edge_threshold_m();

  // pi^-1: masked depth -> camera frame -> object frame. A pixel is used when it and its 4
  // neighbours have depth (erodes the mask by one pixel) and no neighbour is farther than the
  // edge threshold (flying pixels at silhouettes).
  pcl::PointCloud<pcl::PointNormal>::Ptr points(new pcl::PointCloud<pcl::PointNormal>);
  points->reserve(static_cast<size_t>(w) * h / 8);
  for (int v = 1; v + 1 < h; ++v) {
    for (int u = 1; u + 1 < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const uint16_t d = kf.depth_mm[i];
      if (d == 0) continue;
      const uint16_t n[4] = {kf.depth_mm[i - 1], kf.depth_mm[i + 1], kf.depth_mm[i - w],
                             kf.depth_mm[i + w]};
      bool keep = true;
      for (uint16_t dn : n) keep = keep && dn != 0 && std::abs(int(dn) - int(d)) <= edge_m * 1000.0;
      if (!keep) continue;
      const float z = d * 1e-3f;
      const Eigen::Vector3f p_C(static_cast<float>((u + 0.5 - kf.camera.cx_px) / kf.camera.fx_px) * z,
                                static_cast<float>((v + 0.5 - kf.camera.cy_px) / kf.camera.fy_px) * z, z);
      const Eigen::Vector3f p_O = R_OC * p_C + c_O;
      const Eigen::Vector3f view = (c_O - p_O).normalized();
      pcl::PointNormal pt;
      pt.x = p_O.x();
      pt.y = p_O.y();
      pt.z = p_O.z();
      pt.normal_x = view.x();
      pt.normal_y = view.y();
      pt.normal_z = view.z();
      points->push_back(pt);
    }
  }
  ++keyframes_;
  if (points->empty()) return 0;

  // C(.): PCL's voxel grid, then statistical outlier removal, on this keyframe's points.
  pcl::PointCloud<pcl::PointNormal>::Ptr down(new pcl::PointCloud<pcl::PointNormal>);
  pcl::VoxelGrid<pcl::PointNormal> grid;
  const float leaf = static_cast<float>(options_.voxel_size_m());
  grid.setInputCloud(points);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setDownsampleAllData(true);  // averages the view directions too
  grid.filter(*down);
  pcl::PointCloud<pcl::PointNormal> kept;
  if (static_cast<int>(down->size()) > options_.outlier_mean_k()) {
    pcl::StatisticalOutlierRemoval<pcl::PointNormal> sor;
    sor.setInputCloud(down);
    sor.setMeanK(options_.outlier_mean_k());
    sor.setStddevMulThresh(options_.outlier_stddev_mul());
    sor.filter(kept);
  } else {
    kept = *down;
  }

  // Merge into the voxel map in O.
  for (const pcl::PointNormal& pt : kept) {
    const Eigen::Vector3f p(pt.x, pt.y, pt.z);
    Voxel& vx = voxels_[Key(p)];
    vx.sum_p += p.cast<double>();
    vx.sum_view += Eigen::Vector3d(pt.normal_x, pt.normal_y, pt.normal_z);
    ++vx.count;
  }
  return static_cast<int>(kept.size());
}

std::vector<FusedPoint> Fusion::Cloud() const {
  std::vector<std::pair<int64_t, const Voxel*>> sorted;
  sorted.reserve(voxels_.size());
  for (const auto& [key, vx] : voxels_) sorted.emplace_back(key, &vx);
  std::sort(sorted.begin(), sorted.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<FusedPoint> out;
  out.reserve(sorted.size());
  for (const auto& [key, vx] : sorted) {
    FusedPoint p;
    p.p_O = (vx->sum_p / vx->count).cast<float>();
    const Eigen::Vector3d view = vx->sum_view.norm() > 0 ? vx->sum_view.normalized() : Eigen::Vector3d::UnitZ();
    p.view_dir_O = view.cast<float>();
    p.observations = vx->count;
    out.push_back(p);
  }
  return out;
}

}  // namespace aurora::fusion
