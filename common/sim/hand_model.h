#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace aurora::sim {

constexpr int kNumJoints = 16;
constexpr int kNumTactile = 16;
// Finger f (0: +x, 1: -x, 2: +y, 3: the thumb at -y) has joints 4f..4f+3 (abduction, then
// three flexions from root to tip) and tactile channels 4f..4f+3 (proximal, middle and
// distal pad, fingertip).
using JointVector = std::array<double, kNumJoints>;
using TactileVector = std::array<bool, kNumTactile>;

// An oriented box: the shape of the palm and of every finger link.
struct Box {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  // box frame B (centred) in W
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();
};

// Rotation actions in the palm frame W (DESIGN.md §1): A = {-x, -y, +z}.
enum class Axis { kStop = 0, kNegX = 1, kNegY = 2, kPosZ = 3 };
Eigen::Vector3d AxisDirection_W(Axis axis);  // unit vector; zero for kStop

// A four-fingered hand (like the LEAP hand: 4 joints per finger, 16 in all) as simple
// solids around an object held above the palm. W: origin at the palm centre, z along the
// outward palm normal, x/y in the palm plane; the palm is a slab just below z = 0, so it
// hides the object's side that faces it. Fingers curl up around the object from the palm's
// edges. During a rotation the fingers gait (a periodic joint pattern that depends on the
// axis), so the occlusion moves.
class HandModel {
 public:
  // `object_radius_m`: radius of the object's bounding sphere centred at `ObjectCenter_W()`.
  // In the hold pose the distal pads touch a grip sphere of 0.8 of that radius (a grasp
  // touches a non-spherical object inside its bounding sphere: a cube's upper edges lie at
  // 0.82 r); the hand has LEAP-like size for radii of 3-5 cm and is scaled outside that.
  explicit HandModel(double object_radius_m);

  // Where the object's centre is held: above the palm centre, clear of the palm.
  Eigen::Vector3d ObjectCenter_W() const;

  // Joint positions while holding still (grasp pose).
  JointVector HoldJoints() const;
  // Joint positions at `phase_rad` of the gait for a rotation about `axis` (kStop: hold).
  JointVector GaitJoints(Axis axis, double phase_rad) const;

  // Palm and finger links (index 0 is the palm) for joint positions `q`, in W.
  std::vector<Box> Links(const JointVector& q) const;

  // 16 binary contact channels (4 per finger: 3 link pads and the fingertip): true where a
  // link is within `contact_margin_m` of the object's surface, tested against
  // `surface_points_W` (points sampled on the object surface, already in W).
  TactileVector Tactile(const JointVector& q, const std::vector<Eigen::Vector3d>& surface_points_W,
                        double contact_margin_m = 0.002) const;

  double object_radius_m() const { return object_radius_m_; }

  static constexpr int kNumFingers = 4;
  static constexpr int kJointsPerFinger = 4;  // abduction, then 3 flexions (root to tip)
  static constexpr int kLinksPerFinger = 3;
  static constexpr int kTactilePerFinger = 4;  // proximal, middle, distal pad; fingertip

 private:
  struct Finger {
    Eigen::Vector3d p_W_root = Eigen::Vector3d::Zero();  // on the palm's top face
    // Columns: side (abduction moves towards it), bending direction (inwards), straight up.
    Eigen::Matrix3d R_WF = Eigen::Matrix3d::Identity();
    std::array<double, kJointsPerFinger> hold{};          // grasp pose
    Eigen::Vector3d contact_W = Eigen::Vector3d::Zero();  // distal pad on the grip sphere
    Eigen::Vector3d tangent_W = Eigen::Vector3d::Zero();  // along the distal link there
  };

  void PlaceFinger(Finger* finger);
  std::vector<Box> FingerLinks(const JointVector& q, int f) const;

  double object_radius_m_;
  double palm_half_side_m_ = 0;
  double palm_half_thickness_m_ = 0;
  double link_width_m_ = 0;
  double link_thickness_m_ = 0;
  std::array<double, kLinksPerFinger> link_length_m_{};
  double clearance_m_ = 0;
  std::array<Finger, kNumFingers> fingers_;
};

}  // namespace aurora::sim
