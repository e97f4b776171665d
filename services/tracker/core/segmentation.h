#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "common/config/rig_calibration.h"
#include "common/image/image.h"
#include "common/sim/hand_model.h"
#include "services/tracker/proto/tracker_options.pb.h"

namespace aurora::tracker {

// What each step of a Segment call found, in pixels (diagnostics and tests).
struct SegmentationStats {
  int valid_px = 0;      // depth > 0, in the region of interest (Segmentation::roi)
  int workspace_px = 0;  // back-projected into the workspace box
  int hand_px = 0;       // of those, within the margin of a hand link
  int flying_px = 0;     // of the rest, at a depth discontinuity
  int components = 0;    // connected components of at least min_component_px
  int kept_components = 0;
  int bridged_components = 0;  // of those, kept because they were bridged across the hand
  int object_px = 0;           // the mask's pixels
  bool from_previous = false;  // chosen by overlap with the previous mask (else: the start rule)
};

// Checks what field rules cannot (each workspace minimum below its maximum).
// @throws config::ConfigError naming the fields
void ValidateSegmentationOptions(const config::SegmentationOptions& options);

// The object's mask from a depth image, the rig calibration and the hand's joint state (the
// steps are in tracker_options.proto, SegmentationOptions). Keeps the last mask to follow the
// object from frame to frame; Reset() forgets it.
class Segmentation {
 public:
  // `hand`: the hand model (not owned; must outlive this). `camera`, `X_WC`: the depth
  // camera's pinhole model (distortion ignored) and pose in the hand frame W.
  // @throws config::ConfigError for options ValidateSegmentationOptions refuses
  Segmentation(const config::SegmentationOptions& options, const config::CameraModel& camera,
               const Eigen::Isometry3d& X_WC, const sim::HandModel* hand);

  // The mask (255: object) of `depth` with the hand at joints `q`. `removed` (optional): 255
  // where a pixel was removed as the hand's or as a flying pixel (what the object may lie
  // under: the tracker's view check judges no point there).
  // @throws image::ImageError when depth's size is not the camera's
  image::Mask8 Segment(const image::Depth16& depth, const sim::JointVector& q,
                       SegmentationStats* stats = nullptr, image::Mask8* removed = nullptr);

  void Reset() { previous_ = image::Mask8{}; }

  // Pixels [u0, u1) x [v0, v1) that the workspace box can project to.
  struct Roi {
    int u0 = 0, u1 = 0, v0 = 0, v1 = 0;
  };
  const Roi& roi() const { return roi_; }

 private:
  struct Component;
  Roi WorkspaceRoi(const Eigen::Vector3d& lo_W, const Eigen::Vector3d& hi_W) const;
  void BackProjectIntoWorkspace(const image::Depth16& depth, const Eigen::Vector3d& lo_W,
                                const Eigen::Vector3d& hi_W, SegmentationStats* stats);
  void RemoveHand(const sim::JointVector& q, double margin_m, int width, SegmentationStats* stats);
  void RemoveFlyingPixels(const image::Depth16& depth, double jump_m, SegmentationStats* stats);
  std::vector<Component> LabelComponents(const image::Depth16& depth, double jump_m);
  int BridgeAcrossHand(const image::Depth16& depth, const std::vector<Component>& components,
                       std::vector<bool>* keep);

  const config::SegmentationOptions options_;
  const config::CameraModel camera_;
  const Eigen::Isometry3d X_WC_;
  const sim::HandModel* hand_;
  image::Mask8 previous_;
  Roi roi_;
  // Per pixel, kept from call to call (only the region of interest is rewritten): the ray
  // X_WC's rotation applies to a pixel, whether it is still a candidate, its point in W
  // (valid where a candidate), its component label.
  std::vector<Eigen::Vector3f> rays_W_;
  std::vector<uint8_t> keep_;
  std::vector<uint8_t> removed_;    // removed as the hand's or as a flying pixel
  std::vector<int> bridge_dist_;    // BridgeAcrossHand's steps (-1: not reached this round)
  std::vector<uint16_t> bridge_z_;  // the depth where the step's path left a kept component
  std::vector<Eigen::Vector3f> p_W_;
  std::vector<int> labels_;
  std::vector<size_t> flying_, stack_;
};

// Intersection over union of the nonzero pixels of two masks; 1 when both are empty.
// @throws image::ImageError when their sizes differ
double MaskIoU(const image::Mask8& a, const image::Mask8& b);

}  // namespace aurora::tracker
