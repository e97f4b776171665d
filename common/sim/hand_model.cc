#include "common/sim/hand_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/geometry/angles.h"

namespace aurora::sim {
namespace {

using geometry::DegToRad;
using geometry::kPi;

// The hand at scale 1 (LEAP-like proportions). Everything scales with HandScale().
constexpr double kPalmHalfSide_m = 0.045;        // 9 x 9 cm palm
constexpr double kPalmHalfThickness_m = 0.0075;  // 1.5 cm thick, top face at z = 0
constexpr double kRootInset_m = 0.005;           // finger roots just inside the palm's edge
constexpr double kLinkWidth_m = 0.018;           // across the finger
constexpr double kLinkThickness_m = 0.014;       // in the bending direction
constexpr double kLinkLength_m[3] = {0.045, 0.030, 0.025};
// The thumb sits off-centre, so it hides one side of the face towards the camera rather than
// its middle; never more than a share of the object's radius, so it still reaches it.
constexpr double kThumbOffset_m = 0.024;
constexpr double kThumbOffsetMaxFraction = 0.45;
constexpr double kClearance_m = 0.005;  // between the palm and the object's bounding sphere

// Fingertips press to this share of the bounding radius: a grasp touches a non-spherical
// object inside its bounding sphere (a cube's upper edges lie at 0.82 r).
constexpr double kGripRadiusFraction = 0.8;
// Where the distal link touches: its contact point lies this far along it, and the
// fingertip channel covers the distal part beyond kTipStart.
constexpr double kContactAlongDistal = 0.65;
constexpr double kTipStart = 0.6;
// The contact's preferred elevation above the object's equator (over the upper edges).
constexpr double kPreferredElevation_rad = DegToRad(45);

// Gait amplitudes (finger gaiting during a rotation).
constexpr double kGaitAbduction_rad = DegToRad(12);
constexpr double kGaitFlexion_rad = DegToRad(10);
constexpr double kGaitLift_rad = DegToRad(20);

// The hand has LEAP-like dimensions for objects of 3-5 cm bounding radius; it is scaled for
// objects outside that range so that the fingers still reach around them.
double HandScale(double r) {
  if (r > 0.05) return r / 0.05;
  if (r < 0.03) return std::max(0.5, r / 0.03);
  return 1.0;
}

Eigen::Matrix3d RotX(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).matrix(); }
Eigen::Matrix3d RotY(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).matrix(); }

// Distance from point p to the segment [a, b] (2D).
double SegmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-18), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

// Smooth gait profiles over one cycle psi in [0, 2 pi): the stroke pushes along the contact's
// motion while the finger is down (psi in [0, pi]); the lift raises it off on the way back.
double Stroke(double psi) { return -std::cos(psi); }
double Lift(double psi) {
  const double s = 0.5 * (1.0 - std::sin(psi));
  return s * s;
}

// Distance from p to the box (0 inside).
double BoxDistance(const Eigen::Isometry3d& X_BW, const Eigen::Vector3d& half_extents,
                   const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_B = X_BW * p_W;
  return (p_B.cwiseAbs() - half_extents).cwiseMax(0.0).norm();
}

}  // namespace

Eigen::Vector3d AxisDirection_W(Axis axis) {
  switch (axis) {
    case Axis::kNegX:
      return -Eigen::Vector3d::UnitX();
    case Axis::kNegY:
      return -Eigen::Vector3d::UnitY();
    case Axis::kPosZ:
      return Eigen::Vector3d::UnitZ();
    case Axis::kStop:
      break;
  }
  return Eigen::Vector3d::Zero();
}

HandModel::HandModel(double object_radius_m) : object_radius_m_(object_radius_m) {
  const double s = HandScale(object_radius_m);
  palm_half_side_m_ = kPalmHalfSide_m * s;
  palm_half_thickness_m_ = kPalmHalfThickness_m * s;
  link_width_m_ = kLinkWidth_m * s;
  link_thickness_m_ = kLinkThickness_m * s;
  for (int j = 0; j < 3; ++j) link_length_m_[j] = kLinkLength_m[j] * s;
  clearance_m_ = kClearance_m * s;

  // Fingers at +x, -x and +y, the thumb at -y (facing the camera) and off-centre.
  const double root = palm_half_side_m_ - kRootInset_m * s;
  const Eigen::Vector3d roots[kNumFingers] = {
      {root, 0, 0},
      {-root, 0, 0},
      {0, root, 0},
      {std::min(kThumbOffset_m * s, kThumbOffsetMaxFraction * object_radius_m), -root, 0}};
  const Eigen::Vector3d inward[kNumFingers] = {-Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(),
                                               -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY()};
  for (int f = 0; f < kNumFingers; ++f) {
    Finger& finger = fingers_[f];
    finger.p_W_root = roots[f];
    finger.R_WF.col(0) = Eigen::Vector3d::UnitZ().cross(inward[f]);  // side
    finger.R_WF.col(1) = inward[f];                                  // bending direction
    finger.R_WF.col(2) = Eigen::Vector3d::UnitZ();                   // straight finger
    PlaceFinger(&finger);
  }
}

Eigen::Vector3d HandModel::ObjectCenter_W() const {
  return Eigen::Vector3d(0, 0, object_radius_m_ + clearance_m_);
}

// Solves the hold pose of one finger in its bending plane: the distal link lies tangent to
// the grip sphere (radius kGripRadiusFraction r, its inner face touching), at the elevation
// closest to kPreferredElevation_rad for which the two proximal links reach the distal link's
// start (two-link inverse kinematics, knuckle outwards) without entering the sphere.
void HandModel::PlaceFinger(Finger* finger) {
  const Eigen::Vector3d c_W = ObjectCenter_W();
  const Eigen::Vector3d side = finger->R_WF.col(0);
  const Eigen::Vector3d in = finger->R_WF.col(1);
  const Eigen::Vector3d up = finger->R_WF.col(2);
  const Eigen::Vector3d rel = c_W - finger->p_W_root;
  // The grip sphere cut by the finger's plane: a circle around c (in-plane coordinates
  // (a, z) = (along `in`, along `up`) from the root).
  const double grip_r = kGripRadiusFraction * object_radius_m_;
  // An off-centre finger (the thumb) is placed so that the edge of its pad nearest to the
  // centre touches: that edge lies max(0, |offset| - width / 2) off the centre's plane.
  const double off_plane = std::max(0.0, std::abs(rel.dot(side)) - 0.5 * link_width_m_);
  const double circle_r = std::sqrt(std::max(grip_r * grip_r - off_plane * off_plane, 1e-12));
  const Eigen::Vector2d c(rel.dot(in), rel.dot(up));
  const double line_r = circle_r + 0.5 * link_thickness_m_;  // the links' centre lines
  const double L1 = link_length_m_[0], L2 = link_length_m_[1], L3 = link_length_m_[2];

  double best_cost = std::numeric_limits<double>::infinity();
  for (int deg = 5; deg <= 85; ++deg) {
    const double beta = DegToRad(deg);
    const Eigen::Vector2d normal(-std::cos(beta), std::sin(beta));  // centre -> contact
    const Eigen::Vector2d tangent(std::sin(beta), std::cos(beta));  // over the top, inwards
    const Eigen::Vector2d contact = c + line_r * normal;
    const Eigen::Vector2d j3 = contact - kContactAlongDistal * L3 * tangent;
    const double d = j3.norm();
    // Two-link IK from the root (0, 0); angles from the vertical, positive inwards.
    const double reach = std::clamp(d, std::abs(L1 - L2) + 1e-9, L1 + L2 - 1e-9);
    const double gamma = std::atan2(j3.x(), j3.y());
    const double cos_delta = (L1 * L1 + reach * reach - L2 * L2) / (2 * L1 * reach);
    const double psi1 = gamma - std::acos(std::clamp(cos_delta, -1.0, 1.0));
    const Eigen::Vector2d j2(L1 * std::sin(psi1), L1 * std::cos(psi1));
    const Eigen::Vector2d j3_reached = j2 + L2 * (j3 - j2).normalized();
    const double psi2 = std::atan2(j3_reached.x() - j2.x(), j3_reached.y() - j2.y());
    // Penalties: missing the target, proximal links inside the sphere, folding backwards.
    double violation = (j3_reached - j3).norm();
    const double clearance = std::min(SegmentDistance(Eigen::Vector2d::Zero(), j2, c),
                                      SegmentDistance(j2, j3_reached, c));
    violation += std::max(0.0, line_r - clearance);
    const double theta2 = psi2 - psi1, theta3 = beta - psi2;
    violation += std::max(0.0, -theta2) * 0.01 + std::max(0.0, -theta3) * 0.01;
    const double cost = violation * 1e3 + std::abs(beta - kPreferredElevation_rad);
    if (cost < best_cost) {
      best_cost = cost;
      finger->hold = {0.0, psi1, theta2, theta3};
      // Where the pad's inner face touches the grip sphere.
      const Eigen::Vector2d touch = c + circle_r * normal;
      finger->contact_W = finger->p_W_root + touch.x() * in + touch.y() * up;
      finger->tangent_W = tangent.x() * in + tangent.y() * up;
    }
  }
}

JointVector HandModel::HoldJoints() const {
  JointVector q{};
  for (int f = 0; f < kNumFingers; ++f) {
    for (int j = 0; j < kJointsPerFinger; ++j) q[kJointsPerFinger * f + j] = fingers_[f].hold[j];
  }
  return q;
}

// Finger gaiting: each finger pushes its contact along the surface's motion under the
// rotation (v = omega x (p - c)), abducting for the sideways part and flexing for the part in
// its bending plane, then lifts off and returns; the fingers take turns (a quarter cycle
// apart), so at most one is off the object at a time.
JointVector HandModel::GaitJoints(Axis axis, double phase_rad) const {
  JointVector q = HoldJoints();
  if (axis == Axis::kStop) return q;
  const Eigen::Vector3d omega = AxisDirection_W(axis);
  const Eigen::Vector3d c_W = ObjectCenter_W();
  const double grip_r = std::max(kGripRadiusFraction * object_radius_m_, 1e-9);
  for (int f = 0; f < kNumFingers; ++f) {
    const Finger& finger = fingers_[f];
    const Eigen::Vector3d v = omega.cross(finger.contact_W - c_W) / grip_r;
    const double v_side = v.dot(finger.R_WF.col(0));
    const double v_tangent = v.dot(finger.tangent_W);
    const double psi = phase_rad + 0.5 * kPi * f;
    const double stroke = Stroke(psi), lift = Lift(psi);
    double* qf = &q[kJointsPerFinger * f];
    qf[0] += kGaitAbduction_rad * v_side * stroke;
    qf[1] += 0.3 * kGaitFlexion_rad * v_tangent * stroke;
    qf[2] += 0.5 * kGaitFlexion_rad * v_tangent * stroke - 0.5 * kGaitLift_rad * lift;
    qf[3] += 0.5 * kGaitFlexion_rad * v_tangent * stroke - kGaitLift_rad * lift;
  }
  return q;
}

std::vector<Box> HandModel::FingerLinks(const JointVector& q, int f) const {
  const Finger& finger = fingers_[f];
  const double* qf = &q[kJointsPerFinger * f];
  std::vector<Box> links;
  links.reserve(kLinksPerFinger);
  // Abduction about the bending direction (towards +side), then flexion about -side
  // (towards the object) at each joint.
  Eigen::Isometry3d X_WJ = Eigen::Isometry3d::Identity();
  X_WJ.translation() = finger.p_W_root;
  X_WJ.linear() = finger.R_WF * RotY(qf[0]);
  for (int j = 0; j < kLinksPerFinger; ++j) {
    X_WJ.linear() = X_WJ.linear() * RotX(-qf[1 + j]);
    Box box;
    box.X_WB = X_WJ;
    box.X_WB.translation() += X_WJ.linear() * Eigen::Vector3d(0, 0, 0.5 * link_length_m_[j]);
    box.half_extents_m =
        Eigen::Vector3d(0.5 * link_width_m_, 0.5 * link_thickness_m_, 0.5 * link_length_m_[j]);
    links.push_back(box);
    X_WJ.translation() += X_WJ.linear() * Eigen::Vector3d(0, 0, link_length_m_[j]);
  }
  return links;
}

std::vector<Box> HandModel::Links(const JointVector& q) const {
  std::vector<Box> links;
  links.reserve(1 + kNumFingers * kLinksPerFinger);
  Box palm;
  palm.X_WB.translation() = Eigen::Vector3d(0, 0, -palm_half_thickness_m_);
  palm.half_extents_m =
      Eigen::Vector3d(palm_half_side_m_, palm_half_side_m_, palm_half_thickness_m_);
  links.push_back(palm);
  for (int f = 0; f < kNumFingers; ++f) {
    for (const Box& b : FingerLinks(q, f)) links.push_back(b);
  }
  return links;
}

TactileVector HandModel::Tactile(const JointVector& q,
                                 const std::vector<Eigen::Vector3d>& surface_points_W,
                                 double contact_margin_m) const {
  TactileVector tactile{};
  for (int f = 0; f < kNumFingers; ++f) {
    const std::vector<Box> links = FingerLinks(q, f);
    // Channels: proximal pad, middle pad, distal pad, fingertip (the distal link's end).
    Box pads[kTactilePerFinger] = {links[0], links[1], links[2], links[2]};
    const double L3 = link_length_m_[2];
    const Eigen::Vector3d along = links[2].X_WB.linear().col(2);
    pads[2].half_extents_m.z() = 0.5 * kTipStart * L3;
    pads[2].X_WB.translation() -= along * 0.5 * (1.0 - kTipStart) * L3;
    pads[3].half_extents_m.z() = 0.5 * (1.0 - kTipStart) * L3;
    pads[3].X_WB.translation() += along * 0.5 * kTipStart * L3;
    for (int k = 0; k < kTactilePerFinger; ++k) {
      const Eigen::Isometry3d X_BW = pads[k].X_WB.inverse();
      // Cheap rejection: a bounding sphere of the pad.
      const double reach = pads[k].half_extents_m.norm() + contact_margin_m;
      const Eigen::Vector3d centre = pads[k].X_WB.translation();
      bool touch = false;
      for (const Eigen::Vector3d& p : surface_points_W) {
        if ((p - centre).squaredNorm() > reach * reach) continue;
        if (BoxDistance(X_BW, pads[k].half_extents_m, p) <= contact_margin_m) {
          touch = true;
          break;
        }
      }
      tactile[kTactilePerFinger * f + k] = touch;
    }
  }
  return tactile;
}

}  // namespace aurora::sim
