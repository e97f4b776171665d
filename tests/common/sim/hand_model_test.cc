#include "common/sim/hand_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/geometry/angles.h"
#include "common/mesh/object_library.h"
#include "common/mesh/surface_sampling.h"

namespace aurora::sim {
namespace {

using geometry::kPi;

double BoundingRadius(const mesh::ObjectModel& object) {
  double r = 0;
  for (const Eigen::Vector3f& v : object.mesh.vertices) r = std::max(r, double(v.norm()));
  return r;
}

// Distance from p to a box (0 inside).
double Distance(const Box& b, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_B = b.X_WB.inverse() * p_W;
  return (p_B.cwiseAbs() - b.half_extents_m).cwiseMax(0.0).norm();
}

class HandModelTest : public ::testing::Test {
 protected:
  HandModelTest() : cube_(mesh::MakeObject("cube")), dut_(BoundingRadius(cube_)) {
    const Eigen::Vector3d c = dut_.ObjectCenter_W();
    for (const Eigen::Vector3f& p : mesh::SampleSurface(cube_.mesh, 4000, 7)) {
      points_W_.push_back(c + p.cast<double>());
    }
  }

  mesh::ObjectModel cube_;
  HandModel dut_;
  std::vector<Eigen::Vector3d> points_W_;
};

TEST_F(HandModelTest, SixteenJointsPalmAndTwelveFingerBoxes) {
  const JointVector q = dut_.HoldJoints();
  EXPECT_EQ(q.size(), 16u);
  const std::vector<Box> links = dut_.Links(q);
  ASSERT_EQ(links.size(), 13u);
  // The palm: a slab just below z = 0, about 9 x 9 x 1.5 cm.
  const Box& palm = links[0];
  EXPECT_NEAR(palm.X_WB.translation().z() + palm.half_extents_m.z(), 0.0, 1e-12);
  EXPECT_NEAR(2 * palm.half_extents_m.x(), 0.09, 0.02);
  EXPECT_NEAR(2 * palm.half_extents_m.z(), 0.015, 0.005);
  // Every finger link: about 1.8 cm wide, 2.5-4.5 cm long, above the palm.
  for (size_t i = 1; i < links.size(); ++i) {
    EXPECT_NEAR(2 * links[i].half_extents_m.x(), 0.018, 0.005) << i;
    EXPECT_GE(2 * links[i].half_extents_m.z(), 0.02) << i;
    EXPECT_LE(2 * links[i].half_extents_m.z(), 0.05) << i;
    EXPECT_GT(links[i].X_WB.translation().z(), 0.0) << i;
  }
  // The links of a finger are a chain: each starts where the previous one ends.
  for (int f = 0; f < 4; ++f) {
    for (int j = 1; j < 3; ++j) {
      const Box& a = links[1 + 3 * f + j - 1];
      const Box& b = links[1 + 3 * f + j];
      const Eigen::Vector3d end_a = a.X_WB * Eigen::Vector3d(0, 0, a.half_extents_m.z());
      const Eigen::Vector3d start_b = b.X_WB * Eigen::Vector3d(0, 0, -b.half_extents_m.z());
      EXPECT_NEAR((end_a - start_b).norm(), 0.0, 1e-12) << f << " " << j;
    }
  }
}

TEST_F(HandModelTest, ObjectIsHeldClearOfThePalm) {
  const Eigen::Vector3d c = dut_.ObjectCenter_W();
  EXPECT_DOUBLE_EQ(c.x(), 0);
  EXPECT_DOUBLE_EQ(c.y(), 0);
  EXPECT_GT(c.z(), dut_.object_radius_m());
  EXPECT_LT(c.z(), dut_.object_radius_m() + 0.02);
}

TEST_F(HandModelTest, FingersTouchTheDefaultCubeInTheHoldPose) {
  const JointVector q = dut_.HoldJoints();
  const TactileVector t = dut_.Tactile(q, points_W_);
  int on = 0;
  for (bool b : t) on += b;
  std::printf("hold pose tactile:");
  for (bool b : t) std::printf(" %d", int(b));
  std::printf("  (%d of 16 on)\n", on);
  EXPECT_GE(on, 4);
  // Each finger's distal link is near the surface; no link is deep inside the object.
  const std::vector<Box> links = dut_.Links(q);
  for (int f = 0; f < 4; ++f) {
    double nearest = 1e9;
    for (const Eigen::Vector3d& p : points_W_)
      nearest = std::min(nearest, Distance(links[3 + 3 * f], p));
    EXPECT_LT(nearest, 0.003) << "finger " << f;
  }
  // Nothing far away is touched: a cloud moved 10 cm away gives no contact.
  std::vector<Eigen::Vector3d> far = points_W_;
  for (Eigen::Vector3d& p : far) p.z() += 0.2;
  for (bool b : dut_.Tactile(q, far)) EXPECT_FALSE(b);
}

TEST_F(HandModelTest, GaitDependsOnTheAxisAndMovesTheLinksOverAPeriod) {
  const JointVector hold = dut_.HoldJoints();
  EXPECT_EQ(dut_.GaitJoints(Axis::kStop, 1.0), hold);
  const Axis axes[3] = {Axis::kNegX, Axis::kNegY, Axis::kPosZ};
  JointVector at_quarter[3];
  for (int a = 0; a < 3; ++a) {
    double max_joint_change = 0, max_link_move = 0;
    const std::vector<Box> hold_links = dut_.Links(hold);
    for (int k = 0; k < 16; ++k) {
      const double phase = 2 * kPi * k / 16;
      const JointVector q = dut_.GaitJoints(axes[a], phase);
      for (int i = 0; i < 16; ++i)
        max_joint_change = std::max(max_joint_change, std::abs(q[i] - hold[i]));
      const std::vector<Box> links = dut_.Links(q);
      for (size_t i = 0; i < links.size(); ++i) {
        max_link_move = std::max(
            max_link_move, (links[i].X_WB.translation() - hold_links[i].X_WB.translation()).norm());
      }
      // Periodic.
      const JointVector q_next = dut_.GaitJoints(axes[a], phase + 2 * kPi);
      for (int i = 0; i < 16; ++i) EXPECT_NEAR(q[i], q_next[i], 1e-12);
    }
    EXPECT_GT(max_joint_change, 0.1) << "axis " << a;  // > 5.7 degrees
    EXPECT_LT(max_joint_change, 0.6) << "axis " << a;
    EXPECT_GT(max_link_move, 0.005) << "axis " << a;
    at_quarter[a] = dut_.GaitJoints(axes[a], 0.5 * kPi);
  }
  // Different axes, different patterns.
  EXPECT_NE(at_quarter[0], at_quarter[1]);
  EXPECT_NE(at_quarter[1], at_quarter[2]);
  EXPECT_NE(at_quarter[0], at_quarter[2]);
  // Smooth: a small phase step is a small joint step.
  for (int k = 0; k < 100; ++k) {
    const JointVector a = dut_.GaitJoints(Axis::kPosZ, 0.01 * k);
    const JointVector b = dut_.GaitJoints(Axis::kPosZ, 0.01 * k + 0.01);
    for (int i = 0; i < 16; ++i) EXPECT_LT(std::abs(a[i] - b[i]), 0.01);
  }
}

TEST_F(HandModelTest, TactileChangesDuringTheGait) {
  // Over a cycle some channel goes off (a finger lifts) and some stays on.
  int changes = 0;
  const TactileVector hold = dut_.Tactile(dut_.HoldJoints(), points_W_);
  for (int k = 0; k < 16; ++k) {
    const TactileVector t = dut_.Tactile(dut_.GaitJoints(Axis::kPosZ, 2 * kPi * k / 16), points_W_);
    for (int i = 0; i < 16; ++i) changes += t[i] != hold[i];
  }
  EXPECT_GT(changes, 0);
}

TEST(HandModelScaleTest, LargeAndSmallObjectsAreStillGrasped) {
  for (double r : {0.015, 0.03, 0.045, 0.08, 0.2}) {
    SCOPED_TRACE(r);
    const HandModel hand(r);
    const Eigen::Vector3d c = hand.ObjectCenter_W();
    const std::vector<Box> links = hand.Links(hand.HoldJoints());
    ASSERT_EQ(links.size(), 13u);
    for (int f = 0; f < 4; ++f) {
      // The distal link's inner face is near the grip sphere (0.8 r), no link deep inside.
      const Box& distal = links[3 + 3 * f];
      const double centre_line = (distal.X_WB.translation() - c).norm();
      EXPECT_LT(centre_line, 0.8 * r + distal.half_extents_m.y() + 0.3 * distal.half_extents_m.z());
      for (int j = 0; j < 3; ++j) {
        EXPECT_GT(Distance(links[1 + 3 * f + j], c), 0.8 * r - 1e-3) << f << " " << j;
      }
    }
  }
}

}  // namespace
}  // namespace aurora::sim
