#include "services/tracker/core/segmentation.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "common/config/config_loader.h"

namespace aurora::tracker {
struct Segmentation::Component {
  int size_px = 0;
  int overlap_px = 0;  // pixels in the previous mask
  Eigen::Vector3d sum_p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d Centroid_W() const { return sum_p_W / std::max(size_px, 1); }
};

// The pixels the workspace box can project to: the bounding box of its corners' projections
// (the projection of a convex box lies in the hull of its corners'), one pixel of margin; the
// whole image when a corner is not in front of the camera. Every step works inside it only:
// the object and the hand fill a few thousand of the camera's 368,640 pixels.
Segmentation::Roi Segmentation::WorkspaceRoi(const Eigen::Vector3d& lo_W,
                                             const Eigen::Vector3d& hi_W) const {
  const Roi full{0, camera_.width_px, 0, camera_.height_px};
  const Eigen::Isometry3d X_CW = X_WC_.inverse();
  double u_min = 1e30, u_max = -1e30, v_min = 1e30, v_max = -1e30;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p_W((corner & 1) ? hi_W.x() : lo_W.x(),
                              (corner & 2) ? hi_W.y() : lo_W.y(),
                              (corner & 4) ? hi_W.z() : lo_W.z());
    const Eigen::Vector3d p_C = X_CW * p_W;
    if (p_C.z() <= 1e-3) return full;
    // Pixel centres: u + 1/2 = fx x / z + cx (as BackProject inverts it).
    const double u = camera_.fx_px * p_C.x() / p_C.z() + camera_.cx_px - 0.5;
    const double v = camera_.fy_px * p_C.y() / p_C.z() + camera_.cy_px - 0.5;
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  const auto clamp = [](double x, int hi) {
    return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(hi)));
  };
  Roi r;
  r.u0 = clamp(std::floor(u_min) - 1, camera_.width_px);
  r.u1 = clamp(std::ceil(u_max) + 2, camera_.width_px);
  r.v0 = clamp(std::floor(v_min) - 1, camera_.height_px);
  r.v1 = clamp(std::ceil(v_max) + 2, camera_.height_px);
  return r;
}

// Step 1: back-projection p_C = z ((u + 1/2 - cx) / fx, (v + 1/2 - cy) / fy, 1) (pixel centres,
// as the renderer casts them), p_W = X_WC p_C = p_WC + z d_W(u, v), kept inside the workspace
// box. The rays d_W are the camera's, computed once.
void Segmentation::BackProjectIntoWorkspace(const image::Depth16& depth,
                                            const Eigen::Vector3d& lo_W,
                                            const Eigen::Vector3d& hi_W, SegmentationStats* stats) {
  const int w = depth.width;
  if (rays_W_.empty()) {
    rays_W_.resize(static_cast<size_t>(w) * depth.height);
    const Eigen::Matrix3f R_WC = X_WC_.linear().cast<float>();
    for (int v = 0; v < depth.height; ++v) {
      const float y = static_cast<float>((v + 0.5 - camera_.cy_px) / camera_.fy_px);
      for (int u = 0; u < w; ++u) {
        const float x = static_cast<float>((u + 0.5 - camera_.cx_px) / camera_.fx_px);
        rays_W_[static_cast<size_t>(v) * w + u] = R_WC * Eigen::Vector3f(x, y, 1.f);
      }
    }
    keep_.assign(rays_W_.size(), 0);
    removed_.assign(rays_W_.size(), 0);
    bridge_dist_.assign(rays_W_.size(), -1);
    bridge_z_.assign(rays_W_.size(), 0);
    p_W_.resize(rays_W_.size());
    labels_.assign(rays_W_.size(), 0);
  }
  const Eigen::Vector3f p_WC = X_WC_.translation().cast<float>();
  const Eigen::Vector3f lo = lo_W.cast<float>(), hi = hi_W.cast<float>();
  for (int v = roi_.v0; v < roi_.v1; ++v) {
    for (int u = roi_.u0; u < roi_.u1; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      keep_[i] = 0;
      labels_[i] = 0;
      removed_[i] = 0;
      if (depth.data[i] == 0) continue;
      ++stats->valid_px;
      const Eigen::Vector3f p = p_WC + (1e-3f * depth.data[i]) * rays_W_[i];
      if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
      keep_[i] = 1;
      p_W_[i] = p;
      ++stats->workspace_px;
    }
  }
}

// Step 2: the points within `margin_m` of a hand link (an oriented box) at joints q.
void Segmentation::RemoveHand(const sim::JointVector& q, double margin_m, int width,
                              SegmentationStats* stats) {
  struct Link {
    Eigen::Matrix3f R_BW;
    Eigen::Vector3f p_BW;
    Eigen::Vector3f half;
    Eigen::Vector3f centre_W;
    float reach2;  // squared bounding-sphere radius, margin included
  };
  std::vector<Link> links;
  for (const sim::Box& b : hand_->Links(q)) {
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
  for (int v = roi_.v0; v < roi_.v1; ++v) {
    for (int u = roi_.u0; u < roi_.u1; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      if (!keep_[i]) continue;
      const Eigen::Vector3f& p = p_W_[i];
      for (const Link& l : links) {
        if ((p - l.centre_W).squaredNorm() > l.reach2) continue;
        const Eigen::Vector3f p_B = l.R_BW * p + l.p_BW;
        if ((p_B.cwiseAbs() - l.half).cwiseMax(0.f).squaredNorm() <= margin2) {
          keep_[i] = 0;
          removed_[i] = 1;
          ++stats->hand_px;
          break;
        }
      }
    }
  }
}

// Step 3: a pixel with a 4-neighbour nearer by more than `jump_m` is a mixed return between
// a silhouette and what lies behind it (or the surface just behind the silhouette). Depths
// are compared in the image's millimetres (neighbours outside the region of interest too).
void Segmentation::RemoveFlyingPixels(const image::Depth16& depth, double jump_m,
                                      SegmentationStats* stats) {
  const int jump_mm = static_cast<int>(std::lround(1e3 * jump_m));
  const int w = depth.width, h = depth.height;
  const uint16_t* z = depth.data.data();
  flying_.clear();
  const auto nearer = [&](size_t j, int zi) { return z[j] != 0 && z[j] < zi - jump_mm; };
  for (int v = roi_.v0; v < roi_.v1; ++v) {
    for (int u = roi_.u0; u < roi_.u1; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!keep_[i]) continue;
      const int zi = z[i];
      if ((u > 0 && nearer(i - 1, zi)) || (u + 1 < w && nearer(i + 1, zi)) ||
          (v > 0 && nearer(i - w, zi)) || (v + 1 < h && nearer(i + w, zi))) {
        flying_.push_back(i);
      }
    }
  }
  for (const size_t i : flying_) {
    keep_[i] = 0;
    removed_[i] = 1;
  }
  stats->flying_px += static_cast<int>(flying_.size());
}

// Step 4a: 4-connected components of the candidates, neighbours joined when their depths
// differ by at most `jump_m`. Labels are 0 (none) or 1 + the component's index. Candidates
// lie inside the region of interest, so the flood never leaves it.
std::vector<Segmentation::Component> Segmentation::LabelComponents(const image::Depth16& depth,
                                                                   double jump_m) {
  const int jump_mm = static_cast<int>(std::lround(1e3 * jump_m));
  const int w = depth.width;
  const uint16_t* z = depth.data.data();
  const bool has_previous = previous_.width == w && previous_.height == depth.height;
  std::vector<Component> components;
  for (int v0 = roi_.v0; v0 < roi_.v1; ++v0) {
    for (int u0 = roi_.u0; u0 < roi_.u1; ++u0) {
      const size_t seed = static_cast<size_t>(v0) * w + u0;
      if (!keep_[seed] || labels_[seed] != 0) continue;
      components.emplace_back();
      Component& comp = components.back();
      const int label = static_cast<int>(components.size());
      labels_[seed] = label;
      stack_.assign(1, seed);
      while (!stack_.empty()) {
        const size_t i = stack_.back();
        stack_.pop_back();
        ++comp.size_px;
        comp.sum_p_W += p_W_[i].cast<double>();
        if (has_previous && previous_.data[i] != 0) ++comp.overlap_px;
        const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
        const auto visit = [&](size_t j) {
          if (keep_[j] && labels_[j] == 0 && std::abs(z[j] - z[i]) <= jump_mm) {
            labels_[j] = label;
            stack_.push_back(j);
          }
        };
        if (u > roi_.u0) visit(i - 1);
        if (u + 1 < roi_.u1) visit(i + 1);
        if (v > roi_.v0) visit(i - w);
        if (v + 1 < roi_.v1) visit(i + w);
      }
    }
  }
  return components;
}

// Step 4c: a finger across the object splits it into pieces, of which the previous mask may
// overlap only some (a piece coming out from behind the finger overlaps none). From the kept
// components' pixels, a breadth-first walk through removed pixels (the hand's and flying
// ones) of at most bridge_px steps; a component it reaches whose depth there is within
// bridge_depth_m of the depth where the walk left the kept one is kept, and walked from in
// the next round. Returns the number of components it kept.
int Segmentation::BridgeAcrossHand(const image::Depth16& depth,
                                   const std::vector<Component>& components,
                                   std::vector<bool>* keep) {
  const config::SegmentationOptions& o = options_;
  const int w = depth.width;
  const uint16_t* z = depth.data.data();
  const int max_dz_mm = static_cast<int>(std::lround(1e3 * o.bridge_depth_m()));
  const auto kept = [&](size_t i) { return labels_[i] != 0 && (*keep)[labels_[i] - 1]; };
  int bridged = 0;
  for (bool grew = true; grew;) {
    grew = false;
    for (int v = roi_.v0; v < roi_.v1; ++v) {
      for (int u = roi_.u0; u < roi_.u1; ++u) bridge_dist_[static_cast<size_t>(v) * w + u] = -1;
    }
    std::vector<size_t> queue;
    const auto neighbours = [&](size_t i, auto&& f) {
      const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
      if (u > roi_.u0) f(i - 1);
      if (u + 1 < roi_.u1) f(i + 1);
      if (v > roi_.v0) f(i - w);
      if (v + 1 < roi_.v1) f(i + w);
    };
    for (int v = roi_.v0; v < roi_.v1; ++v) {
      for (int u = roi_.u0; u < roi_.u1; ++u) {
        const size_t i = static_cast<size_t>(v) * w + u;
        if (!kept(i)) continue;
        neighbours(i, [&](size_t j) {
          if (removed_[j] && bridge_dist_[j] < 0) {
            bridge_dist_[j] = 1;
            bridge_z_[j] = z[i];
            queue.push_back(j);
          }
        });
      }
    }
    for (size_t head = 0; head < queue.size(); ++head) {
      const size_t i = queue[head];
      neighbours(i, [&](size_t j) {
        if (labels_[j] != 0 && !(*keep)[labels_[j] - 1]) {
          const Component& c = components[labels_[j] - 1];
          if (c.size_px >= o.min_component_px() && std::abs(z[j] - bridge_z_[i]) <= max_dz_mm) {
            (*keep)[labels_[j] - 1] = true;
            ++bridged;
            grew = true;
          }
        } else if (removed_[j] && bridge_dist_[j] < 0 && bridge_dist_[i] < o.bridge_px()) {
          bridge_dist_[j] = bridge_dist_[i] + 1;
          bridge_z_[j] = bridge_z_[i];
          queue.push_back(j);
        }
      });
    }
  }
  return bridged;
}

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
  const config::SegmentationOptions& o = options_;
  roi_ = WorkspaceRoi(
      Eigen::Vector3d(o.workspace_min_x_m(), o.workspace_min_y_m(), o.workspace_min_z_m()),
      Eigen::Vector3d(o.workspace_max_x_m(), o.workspace_max_y_m(), o.workspace_max_z_m()));
}

image::Mask8 Segmentation::Segment(const image::Depth16& depth, const sim::JointVector& q,
                                   SegmentationStats* stats_out, image::Mask8* removed) {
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
  BackProjectIntoWorkspace(depth, lo_W, hi_W, &stats);
  if (hand_ != nullptr) RemoveHand(q, o.hand_margin_m(), depth.width, &stats);
  RemoveFlyingPixels(depth, o.depth_jump_m(), &stats);
  const std::vector<Component> components = LabelComponents(depth, o.depth_jump_m());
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

  if (o.bridge_px() > 0 && std::find(keep.begin(), keep.end(), true) != keep.end()) {
    stats.bridged_components = BridgeAcrossHand(depth, components, &keep);
  }

  image::Mask8 mask;
  mask.width = depth.width;
  mask.height = depth.height;
  mask.data.assign(depth.data.size(), 0);
  for (size_t k = 0; k < keep.size(); ++k) stats.kept_components += keep[k] ? 1 : 0;
  for (int v = roi_.v0; v < roi_.v1; ++v) {
    for (int u = roi_.u0; u < roi_.u1; ++u) {
      const size_t i = static_cast<size_t>(v) * depth.width + u;
      if (labels_[i] != 0 && keep[labels_[i] - 1]) {
        mask.data[i] = 255;
        ++stats.object_px;
      }
    }
  }
  if (removed != nullptr) {
    removed->width = depth.width;
    removed->height = depth.height;
    removed->data.assign(depth.data.size(), 0);
    for (int v = roi_.v0; v < roi_.v1; ++v) {
      for (int u = roi_.u0; u < roi_.u1; ++u) {
        const size_t i = static_cast<size_t>(v) * depth.width + u;
        if (removed_[i]) removed->data[i] = 255;
      }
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
