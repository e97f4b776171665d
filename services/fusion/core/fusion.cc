#include "services/fusion/core/fusion.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>

namespace aurora::fusion {
namespace {

constexpr int kKeyBits = 21;  // per axis: +-2^20 voxels
constexpr int64_t kKeyOffset = int64_t{1} << (kKeyBits - 1);

using PointCloud = pcl::PointCloud<pcl::PointNormal>;

// pi^-1: the masked depth back-projected into the camera frame C. A pixel is used when it and
// its 4 neighbours have depth (erodes the mask by one pixel) and no neighbour is farther than
// `edge_m` (flying pixels at silhouettes).
std::vector<Eigen::Vector3f> BackProject(const DepthKeyframe& kf, double edge_m) {
  const int w = kf.width, h = kf.height;
  std::vector<Eigen::Vector3f> points_C;
  points_C.reserve(static_cast<size_t>(w) * h / 8);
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
      points_C.emplace_back(static_cast<float>((u + 0.5 - kf.camera.cx_px) / kf.camera.fx_px) * z,
                            static_cast<float>((v + 0.5 - kf.camera.cy_px) / kf.camera.fy_px) * z,
                            z);
    }
  }
  return points_C;
}

// T_OC: the points into the object frame O, each with its unit direction towards the camera
// (in the normal fields, which PCL's voxel grid averages with the points).
PointCloud::Ptr ToObjectFrame(const std::vector<Eigen::Vector3f>& points_C,
                              const Eigen::Isometry3d& X_OC) {
  const Eigen::Vector3f c_O = X_OC.translation().cast<float>();  // camera centre in O
  const Eigen::Matrix3f R_OC = X_OC.linear().cast<float>();
  PointCloud::Ptr points_O(new PointCloud);
  points_O->reserve(points_C.size());
  for (const Eigen::Vector3f& p_C : points_C) {
    const Eigen::Vector3f p_O = R_OC * p_C + c_O;
    const Eigen::Vector3f view = (c_O - p_O).normalized();
    pcl::PointNormal pt;
    pt.x = p_O.x();
    pt.y = p_O.y();
    pt.z = p_O.z();
    pt.normal_x = view.x();
    pt.normal_y = view.y();
    pt.normal_z = view.z();
    points_O->push_back(pt);
  }
  return points_O;
}

// C(.): PCL's voxel grid, then statistical outlier removal, on one keyframe's points.
PointCloud Filter(const PointCloud::Ptr& points_O, const config::FusionOptions& options) {
  PointCloud::Ptr down(new PointCloud);
  pcl::VoxelGrid<pcl::PointNormal> grid;
  const float leaf = static_cast<float>(options.voxel_size_m());
  grid.setInputCloud(points_O);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setDownsampleAllData(true);  // averages the view directions too
  grid.filter(*down);
  if (static_cast<int>(down->size()) <= options.outlier_mean_k()) return *down;
  PointCloud kept;
  pcl::StatisticalOutlierRemoval<pcl::PointNormal> sor;
  sor.setInputCloud(down);
  sor.setMeanK(options.outlier_mean_k());
  sor.setStddevMulThresh(options.outlier_stddev_mul());
  sor.filter(kept);
  return kept;
}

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

// P_t = C(P_{t-1} U T_OC pi^-1(D_t, M_t, K)), with C(.) applied to the keyframe's points
// before they merge into the voxel map.
int Fusion::Integrate(const DepthKeyframe& kf) {
  const std::vector<Eigen::Vector3f> points_C = BackProject(kf, options_.edge_threshold_m());
  ++keyframes_;
  if (points_C.empty()) return 0;
  const PointCloud::Ptr points_O = ToObjectFrame(points_C, kf.X_CO.inverse());
  const PointCloud kept = Filter(points_O, options_);
  for (const pcl::PointNormal& pt : kept) {
    Merge(Eigen::Vector3f(pt.x, pt.y, pt.z),
          Eigen::Vector3f(pt.normal_x, pt.normal_y, pt.normal_z));
  }
  return static_cast<int>(kept.size());
}

void Fusion::Merge(const Eigen::Vector3f& p_O, const Eigen::Vector3f& view_dir_O) {
  Voxel& vx = voxels_[Key(p_O)];
  vx.sum_p += p_O.cast<double>();
  vx.sum_view += view_dir_O.cast<double>();
  ++vx.count;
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
    const Eigen::Vector3d view =
        vx->sum_view.norm() > 0 ? vx->sum_view.normalized() : Eigen::Vector3d::UnitZ();
    p.view_dir_O = view.cast<float>();
    p.observations = vx->count;
    out.push_back(p);
  }
  return out;
}

}  // namespace aurora::fusion
