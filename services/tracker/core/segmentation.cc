#include "services/tracker/core/segmentation.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "common/config/config_loader.h"

namespace aurora::tracker {
namespace {

// Per pixel: is it still a candidate, and its point in W (valid where a candidate).
struct Candidates {
  int width = 0, height = 0;
  std::vector<uint8_t> keep;
  std::vector<Eigen::Vector3f> p_W;
  std::vector<float> z_m;  // measured depth of every pixel, 0 = none
};

struct Component {
  int size_px = 0;
  int overlap_px = 0;  // pixels in the previous mask
  Eigen::Vector3d sum_p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d Centroid_W() const { return sum_p_W / std::max(size_px, 1); }
};

// Step 1: back-projection p_C = z ((u + 1/2 - cx) / fx, (v + 1/2 - cy) / fy, 1) (pixel centres,
// as the renderer casts them), p_W = X_WC p_C, kept inside the workspace box.
Candidates BackProjectIntoWorkspace(const image::Depth16& depth, const config::CameraModel& k,
                                    const Eigen::Isometry3d& X_WC, const Eigen::Vector3d& lo_W,
                                    const Eigen::Vector3d& hi_W, SegmentationStats* stats) {
  Candidates c;
  c.width = depth.width;
  c.height = depth.height;
  const size_t n = depth.data.size();
  c.keep.assign(n, 0);
  c.p_W.resize(n);
  c.z_m.resize(n);
  const Eigen::Matrix3f R_WC = X_WC.linear().cast<float>();
  const Eigen::Vector3f p_WC = X_WC.translation().cast<float>();
  const Eigen::Vector3f lo = lo_W.cast<float>(), hi = hi_W.cast<float>();
  for (int v = 0; v < depth.height; ++v) {
    const float y = static_cast<float>((v + 0.5 - k.cy_px) / k.fy_px);
    for (int u = 0; u < depth.width; ++u) {
      const size_t i = static_cast<size_t>(v) * depth.width + u;
      const float z = 1e-3f * depth.data[i];
      c.z_m[i] = z;
      if (depth.data[i] == 0) continue;
      ++stats->valid_px;
      const float x = static_cast<float>((u + 0.5 - k.cx_px) / k.fx_px);
      const Eigen::Vector3f p = R_WC * Eigen::Vector3f(z * x, z * y, z) + p_WC;
      if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
      c.keep[i] = 1;
      c.p_W[i] = p;
      ++stats->workspace_px;
    }
  }
  return c;
}

// Step 2: the points within `margin_m` of a hand link (an oriented box) at joints q.
void RemoveHand(const sim::HandModel& hand, const sim::JointVector& q, double margin_m,
                Candidates* c, SegmentationStats* stats) {
  struct Link {
    Eigen::Matrix3f R_BW;
    Eigen::Vector3f p_BW;
    Eigen::Vector3f half;
    Eigen::Vector3f centre_W;
    float reach2;  // squared bounding-sphere radius, margin included
  };
  std::vector<Link> links;
  for (const sim::Box& b : hand.Links(q)) {
    Link l;
    const Eigen::Isometry3d X_BW = b.X_WB.inverse();
    l.R_BW = X_BW.linear().cast<float>();
    l.p_BW = X_BW.translation().cast<float>();
    l.half = b.half_extents_m.cast<float>();
    l.centre_W = b.X_WB.translation().cast<float>();
    const float reach = static_cast<float>(b.half_extents_m.norm() + margin_m);
    l.reach2 = reach * reach;
    links.push_back(l);
  }
  const float margin2 = static_cast<float>(margin_m * margin_m);
  for (size_t i = 0; i < c->keep.size(); ++i) {
    if (!c->keep[i]) continue;
    const Eigen::Vector3f& p = c->p_W[i];
    for (const Link& l : links) {
      if ((p - l.centre_W).squaredNorm() > l.reach2) continue;
      const Eigen::Vector3f p_B = l.R_BW * p + l.p_BW;
      if ((p_B.cwiseAbs() - l.half).cwiseMax(0.f).squaredNorm() <= margin2) {
        c->keep[i] = 0;
        ++stats->hand_px;
        break;
      }
    }
  }
}

// Step 3: a pixel with a 4-neighbour nearer by more than `jump_m` is a mixed return between
// a silhouette and what lies behind it (or the surface just behind the silhouette).
void RemoveFlyingPixels(double jump_m, Candidates* c, SegmentationStats* stats) {
  const float jump = static_cast<float>(jump_m);
  const int w = c->width, h = c->height;
  std::vector<size_t> flying;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!c->keep[i]) continue;
      const float z = c->z_m[i];
      const bool nearer = (u > 0 && c->z_m[i - 1] > 0 && c->z_m[i - 1] < z - jump) ||
                          (u + 1 < w && c->z_m[i + 1] > 0 && c->z_m[i + 1] < z - jump) ||
                          (v > 0 && c->z_m[i - w] > 0 && c->z_m[i - w] < z - jump) ||
                          (v + 1 < h && c->z_m[i + w] > 0 && c->z_m[i + w] < z - jump);
      if (nearer) flying.push_back(i);
    }
  }
  for (const size_t i : flying) c->keep[i] = 0;
  stats->flying_px += static_cast<int>(flying.size());
}

// Step 4a: 4-connected components of the candidates, neighbours joined when their depths
// differ by at most `jump_m`. Labels are 0 (none) or 1 + the component's index.
std::vector<Component> LabelComponents(const Candidates& c, double jump_m,
                                       const image::Mask8& previous, std::vector<int>* labels) {
  const float jump = static_cast<float>(jump_m);
  const int w = c.width, h = c.height;
  const bool has_previous = previous.width == w && previous.height == h;
  labels->assign(c.keep.size(), 0);
  std::vector<Component> components;
  std::vector<size_t> stack;
  for (size_t seed = 0; seed < c.keep.size(); ++seed) {
    if (!c.keep[seed] || (*labels)[seed] != 0) continue;
    components.emplace_back();
    Component& comp = components.back();
    const int label = static_cast<int>(components.size());
    (*labels)[seed] = label;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      ++comp.size_px;
      comp.sum_p_W += c.p_W[i].cast<double>();
      if (has_previous && previous.data[i] != 0) ++comp.overlap_px;
      const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
      const auto visit = [&](size_t j) {
        if (c.keep[j] && (*labels)[j] == 0 && std::abs(c.z_m[j] - c.z_m[i]) <= jump) {
          (*labels)[j] = label;
          stack.push_back(j);
        }
      };
      if (u > 0) visit(i - 1);
      if (u + 1 < w) visit(i + 1);
      if (v > 0) visit(i - w);
      if (v + 1 < h) visit(i + w);
    }
  }
  return components;
}

}  // namespace

void ValidateSegmentationOptions(const config::SegmentationOptions& o) {
  const auto check = [](double lo, double hi, const char* axis) {
    if (!(lo < hi)) {
      throw config::ConfigError(std::string("segmentation: workspace_min_") + axis + "_m (" +
                                std::to_string(lo) + ") must be below workspace_max_" + axis +
                                "_m (" + std::to_string(hi) + ")");
    }
  };
  check(o.workspace_min_x_m(), o.workspace_max_x_m(), "x");
  check(o.workspace_min_y_m(), o.workspace_max_y_m(), "y");
  check(o.workspace_min_z_m(), o.workspace_max_z_m(), "z");
}

Segmentation::Segmentation(const config::SegmentationOptions& options,
                           const config::CameraModel& camera, const Eigen::Isometry3d& X_WC,
                           const sim::HandModel* hand)
    : options_(options), camera_(camera), X_WC_(X_WC), hand_(hand) {
  ValidateSegmentationOptions(options_);
}

image::Mask8 Segmentation::Segment(const image::Depth16& depth, const sim::JointVector& q,
                                   SegmentationStats* stats_out) {
  if (depth.width != camera_.width_px || depth.height != camera_.height_px ||
      depth.data.size() != static_cast<size_t>(depth.width) * depth.height) {
    throw image::ImageError(
        "segmentation: depth image " + std::to_string(depth.width) + "x" +
        std::to_string(depth.height) + " (" + std::to_string(depth.data.size()) +
        " pixels) does not match the calibrated camera's " + std::to_string(camera_.width_px) +
        "x" + std::to_string(camera_.height_px));
  }
  SegmentationStats stats;
  const config::SegmentationOptions& o = options_;
  const Eigen::Vector3d lo_W(o.workspace_min_x_m(), o.workspace_min_y_m(), o.workspace_min_z_m());
  const Eigen::Vector3d hi_W(o.workspace_max_x_m(), o.workspace_max_y_m(), o.workspace_max_z_m());
  Candidates c = BackProjectIntoWorkspace(depth, camera_, X_WC_, lo_W, hi_W, &stats);
  if (hand_ != nullptr) RemoveHand(*hand_, q, o.hand_margin_m(), &c, &stats);
  RemoveFlyingPixels(o.depth_jump_m(), &c, &stats);

  std::vector<int> labels;
  const std::vector<Component> components =
      LabelComponents(c, o.depth_jump_m(), previous_, &labels);
  std::vector<bool> keep(components.size(), false);
  int best = -1;
  for (size_t k = 0; k < components.size(); ++k) {
    const Component& comp = components[k];
    if (comp.size_px < o.min_component_px()) continue;
    ++stats.components;
    if (comp.overlap_px == 0) continue;
    if (best < 0 || comp.overlap_px > components[best].overlap_px) best = static_cast<int>(k);
    if (comp.overlap_px >= o.keep_overlap_fraction() * comp.size_px) keep[k] = true;
  }
  if (best >= 0) {
    keep[best] = true;
    stats.from_previous = true;
  } else {
    // The start (or the object lost): what lies near where the object is held.
    const Eigen::Vector3d centre_W(0.5 * (lo_W.x() + hi_W.x()), 0.5 * (lo_W.y() + hi_W.y()),
                                   o.workspace_centre_z_m());
    for (size_t k = 0; k < components.size(); ++k) {
      const Component& comp = components[k];
      if (comp.size_px < o.min_component_px()) continue;
      if ((comp.Centroid_W() - centre_W).norm() <= o.start_radius_m()) keep[k] = true;
    }
  }

  image::Mask8 mask;
  mask.width = depth.width;
  mask.height = depth.height;
  mask.data.assign(depth.data.size(), 0);
  for (size_t k = 0; k < keep.size(); ++k) stats.kept_components += keep[k] ? 1 : 0;
  for (size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] != 0 && keep[labels[i] - 1]) {
      mask.data[i] = 255;
      ++stats.object_px;
    }
  }
  previous_ = mask;
  if (stats_out != nullptr) *stats_out = stats;
  return mask;
}

double MaskIoU(const image::Mask8& a, const image::Mask8& b) {
  if (a.width != b.width || a.height != b.height || a.data.size() != b.data.size()) {
    throw image::ImageError("mask IoU: masks of " + std::to_string(a.width) + "x" +
                            std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                            std::to_string(b.height) + " pixels");
  }
  int64_t intersection = 0, uni = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const bool x = a.data[i] != 0, y = b.data[i] != 0;
    intersection += (x && y) ? 1 : 0;
    uni += (x || y) ? 1 : 0;
  }
  return uni == 0 ? 1.0 : static_cast<double>(intersection) / static_cast<double>(uni);
}

}  // namespace aurora::tracker
