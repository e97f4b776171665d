#include "services/tracker/core/segmentation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "common/config/config_loader.h"
#include "services/tracker/testing/synthetic_depth_scene.h"

namespace aurora::tracker {
namespace {

using synthetic::RenderSyntheticFrame;
using synthetic::Sphere;
using synthetic::SyntheticFrame;

int Count(const image::Mask8& m) {
  int n = 0;
  for (const uint8_t x : m.data) n += x != 0 ? 1 : 0;
  return n;
}

// Pixels set in both.
int Overlap(const image::Mask8& a, const image::Mask8& b) {
  int n = 0;
  for (size_t i = 0; i < a.data.size(); ++i) n += (a.data[i] != 0 && b.data[i] != 0) ? 1 : 0;
  return n;
}

class SegmentationTest : public ::testing::Test {
 protected:
  SegmentationTest()
      : rig_(config::LoadRig(std::string(AURORA_TEST_CONFIG_DIR) + "/rig_calibration.pbtxt")),
        hand_(0.04) {}

  void Make(const std::string& text = "") {
    config::ParseConfigText(text, "segmentation.pbtxt", &options_);
    dut_ = std::make_unique<Segmentation>(options_, rig_.camera, rig_.X_WC, &hand_);
  }

  // The object (a 3 cm sphere where the hand holds it) in the hand at joints q, a wall behind.
  SyntheticFrame Scene(const sim::JointVector& q, std::vector<Sphere> extra = {}) {
    extra.push_back(Sphere{hand_.ObjectCenter_W(), 0.03, true});
    return RenderSyntheticFrame(rig_, extra, hand_.Links(q));
  }

  // The hold pose with the thumb (finger 3) swung sideways and its tip curled less.
  sim::JointVector MovedThumb() const {
    sim::JointVector q = hand_.HoldJoints();
    q[12] += 0.5;
    q[15] -= 0.4;
    return q;
  }

  config::Rig rig_;
  sim::HandModel hand_;
  config::SegmentationOptions options_;
  std::unique_ptr<Segmentation> dut_;
};

TEST_F(SegmentationTest, MaskIsTheObjectNotTheHandNorTheBackground) {
  Make();
  const sim::JointVector q = hand_.HoldJoints();
  const SyntheticFrame f = Scene(q);
  ASSERT_GT(Count(f.mask_true), 1000);
  ASSERT_GT(Count(f.hand_true), 1000);  // the fingers are in view, in front of the object too
  SegmentationStats stats;
  const image::Mask8 mask = dut_->Segment(f.depth, q, &stats);
  EXPECT_EQ(Overlap(mask, f.hand_true), 0);
  EXPECT_EQ(Count(mask) - Overlap(mask, f.mask_true), 0) << "nothing but the object";
  EXPECT_GT(MaskIoU(mask, f.mask_true), 0.85);
  EXPECT_GT(stats.hand_px, 1000);
  EXPECT_GT(stats.valid_px, stats.workspace_px);  // the wall is outside the workspace
  EXPECT_FALSE(stats.from_previous);
  EXPECT_EQ(stats.object_px, Count(mask));
}

// The pixels removed as the hand's go out beside the mask (the tracker's view check judges
// no object point there): on the hand, never on the mask, as many as the stats count at least.
TEST_F(SegmentationTest, ReportsThePixelsItRemovedAsTheHands) {
  Make();
  const sim::JointVector q = hand_.HoldJoints();
  const SyntheticFrame f = Scene(q);
  SegmentationStats stats;
  image::Mask8 removed;
  const image::Mask8 mask = dut_->Segment(f.depth, q, &stats, &removed);
  ASSERT_EQ(removed.width, f.depth.width);
  ASSERT_EQ(removed.height, f.depth.height);
  EXPECT_EQ(Overlap(removed, mask), 0);
  EXPECT_GE(Count(removed), stats.hand_px);
  EXPECT_LE(Count(removed), stats.hand_px + stats.flying_px);
  // Mostly the hand's pixels (the margin takes some of the object's next to a finger).
  EXPECT_GT(Overlap(removed, f.hand_true), Count(removed) / 2);
  // The same frame without a hand model removes nothing as the hand's.
  Segmentation no_hand(options_, rig_.camera, rig_.X_WC, nullptr);
  SegmentationStats stats_no_hand;
  no_hand.Segment(f.depth, q, &stats_no_hand, &removed);
  EXPECT_EQ(Count(removed), stats_no_hand.flying_px);
}

TEST_F(SegmentationTest, HandRemovalUsesTheReportedJoints) {
  const sim::JointVector q = MovedThumb();
  const SyntheticFrame f = Scene(q);
  Make();
  const image::Mask8 right = dut_->Segment(f.depth, q);
  EXPECT_EQ(Overlap(right, f.hand_true), 0);
  EXPECT_GT(MaskIoU(right, f.mask_true), 0.85);
  // The same frame segmented with the hold joints: the moved thumb is taken for the object.
  Make();
  const image::Mask8 wrong = dut_->Segment(f.depth, hand_.HoldJoints());
  EXPECT_GT(Overlap(wrong, f.hand_true), 200);
  EXPECT_LT(MaskIoU(wrong, f.mask_true), MaskIoU(right, f.mask_true));
}

TEST_F(SegmentationTest, LargerMarginRemovesMoreOfTheObjectNearTheFingers) {
  const sim::JointVector q = hand_.HoldJoints();
  const SyntheticFrame f = Scene(q);
  Make("hand_margin_m: 0.002");
  const int thin = Count(dut_->Segment(f.depth, q));
  Make("hand_margin_m: 0.02");
  const int thick = Count(dut_->Segment(f.depth, q));
  EXPECT_LT(thick, thin);
}

TEST_F(SegmentationTest, FlyingPixelsAtTheSilhouetteAreRemoved) {
  Make();
  const sim::JointVector q = hand_.HoldJoints();
  SyntheticFrame f = Scene(q);
  // Mixed returns 2 cm behind the object on the wall pixels next to its silhouette (inside
  // the workspace box, and connected to nothing but the object's edge).
  std::vector<size_t> flying;
  const int w = f.depth.width, h = f.depth.height;
  const image::Depth16 clean = f.depth;
  for (int v = 1; v + 1 < h; ++v) {
    for (int u = 1; u + 1 < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (f.mask_true.data[i] != 0 || f.hand_true.data[i] != 0) continue;
      for (const size_t j : {i - 1, i + 1, i - w, i + w}) {
        if (f.mask_true.data[j] != 0) {
          f.depth.data[i] = static_cast<uint16_t>(clean.data[j] + 20);
          flying.push_back(i);
          break;
        }
      }
    }
  }
  ASSERT_GT(flying.size(), 20u);
  SegmentationStats stats;
  const image::Mask8 mask = dut_->Segment(f.depth, q, &stats);
  for (const size_t i : flying) ASSERT_EQ(mask.data[i], 0) << "flying pixel " << i << " kept";
  EXPECT_GE(stats.flying_px, static_cast<int>(flying.size()));
  EXPECT_GT(MaskIoU(mask, f.mask_true), 0.85);
}

TEST_F(SegmentationTest, FollowsTheComponentOfThePreviousMask) {
  Make();
  const sim::JointVector q = hand_.HoldJoints();
  const SyntheticFrame first = Scene(q);
  const image::Mask8 m0 = dut_->Segment(first.depth, q);
  ASSERT_GT(MaskIoU(m0, first.mask_true), 0.85);
  // A second, larger thing appears in the workspace, apart from the object: it does not
  // overlap the last mask, so it is not the object.
  const Sphere distractor{hand_.ObjectCenter_W() + Eigen::Vector3d(0.0, -0.02, 0.07), 0.03, false};
  const SyntheticFrame second = Scene(q, {distractor});
  SegmentationStats stats;
  const image::Mask8 m1 = dut_->Segment(second.depth, q, &stats);
  EXPECT_TRUE(stats.from_previous);
  EXPECT_GE(stats.components, 2);
  EXPECT_EQ(stats.kept_components, 1);
  EXPECT_GT(MaskIoU(m1, second.mask_true), 0.85);
  // Without that memory (Reset: the start) both lie near the workspace centre.
  dut_->Reset();
  const image::Mask8 fresh = dut_->Segment(second.depth, q, &stats);
  EXPECT_FALSE(stats.from_previous);
  EXPECT_GT(Count(fresh), Count(m1));
}

// A finger across the object splits its image into pieces; a piece the last mask did not see
// (here: hidden in the first frame by a depth dropout beyond a row or column of the image) is
// kept only when it is bridged across the hand (bridge_px), and nothing of the hand comes
// with it.
TEST_F(SegmentationTest, JoinsPiecesThatAFingerSplitsApart) {
  // The object: a 2 cm sphere 3 cm behind a finger link as the camera sees it (the first link
  // whose image splits it into pieces).
  const sim::JointVector q = hand_.HoldJoints();
  const std::vector<sim::Box> links = hand_.Links(q);
  SyntheticFrame f;
  for (size_t k = 1; k < links.size(); ++k) {
    const Eigen::Vector3d c = links[k].X_WB.translation();
    const Eigen::Vector3d behind = c + 0.03 * (c - rig_.X_WC.translation()).normalized();
    f = RenderSyntheticFrame(rig_, {Sphere{behind, 0.02, true}}, links);
    Make();
    SegmentationStats stats;
    dut_->Segment(f.depth, q, &stats);
    if (stats.components >= 2) break;
  }
  const int w = f.depth.width;
  // The first frame without the object's pixels whose row (by_row) or column is >= `split`.
  const auto first_frame = [&](bool by_row, int split) {
    image::Depth16 d = f.depth;
    for (size_t i = 0; i < d.data.size(); ++i) {
      const int c = by_row ? static_cast<int>(i / w) : static_cast<int>(i % w);
      if (c >= split && f.mask_true.data[i] != 0) d.data[i] = 0;
    }
    return d;
  };
  const auto second_mask = [&](const std::string& text, bool by_row, int split,
                               SegmentationStats* stats) {
    Make(text);
    dut_->Segment(first_frame(by_row, split), q);
    return dut_->Segment(f.depth, q, stats);
  };
  // A row or column beyond which a piece is lost without the bridge.
  Make();
  const double whole = MaskIoU(dut_->Segment(f.depth, q), f.mask_true);  // the start rule's
  bool by_row = false;
  int split = -1;
  SegmentationStats off_stats;
  for (const bool row : {false, true}) {
    const int n = row ? f.depth.height : w;
    for (int c = 0; c < n && split < 0; c += 2) {
      const image::Mask8 m = second_mask("", row, c, &off_stats);
      if (Count(m) > 0 && MaskIoU(m, f.mask_true) < whole - 0.2) {
        by_row = row;
        split = c;
      }
    }
  }
  ASSERT_GE(split, 0) << "no finger link splits the object";
  const image::Mask8 off = second_mask("", by_row, split, &off_stats);
  SegmentationStats on_stats;
  const image::Mask8 on = second_mask("bridge_px: 40", by_row, split, &on_stats);
  EXPECT_GE(off_stats.components, 2);
  EXPECT_EQ(off_stats.bridged_components, 0);
  EXPECT_GE(on_stats.bridged_components, 1);
  EXPECT_NEAR(MaskIoU(on, f.mask_true), whole, 0.01);
  EXPECT_GT(MaskIoU(on, f.mask_true), MaskIoU(off, f.mask_true) + 0.1);
  EXPECT_EQ(Overlap(on, f.hand_true), 0);
  EXPECT_EQ(Count(on) - Overlap(on, f.mask_true), 0) << "nothing but the object";
  // A bridge shorter than the finger's width in pixels joins nothing.
  SegmentationStats short_stats;
  second_mask("bridge_px: 1", by_row, split, &short_stats);
  EXPECT_EQ(short_stats.bridged_components, 0);
}

TEST_F(SegmentationTest, DepthOfAnotherSizeIsRefusedWithBothSizes) {
  Make();
  image::Depth16 small;
  small.width = 320;
  small.height = 288;
  small.data.assign(320 * 288, 600);
  try {
    dut_->Segment(small, hand_.HoldJoints());
    FAIL() << "no error";
  } catch (const image::ImageError& e) {
    EXPECT_NE(std::string(e.what()).find("320x288"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("640x576"), std::string::npos) << e.what();
  }
  image::Depth16 short_data = small;
  short_data.width = 640;
  short_data.height = 576;  // but only 320 x 288 values
  EXPECT_THROW(dut_->Segment(short_data, hand_.HoldJoints()), image::ImageError);
}

TEST_F(SegmentationTest, MaskIoUOfMasksOfDifferentSizesIsAnError) {
  image::Mask8 a, b;
  a.width = 4;
  a.height = 1;
  a.data = {255, 255, 0, 0};
  b = a;
  EXPECT_DOUBLE_EQ(MaskIoU(a, b), 1.0);
  b.data = {0, 255, 255, 0};
  EXPECT_DOUBLE_EQ(MaskIoU(a, b), 1.0 / 3.0);
  b.width = 2;
  b.height = 2;
  EXPECT_THROW(MaskIoU(a, b), image::ImageError);
}

TEST_F(SegmentationTest, AnEmptyWorkspaceBoxIsAConfigError) {
  try {
    Make("workspace_min_z_m: 0.2 workspace_max_z_m: 0.1");
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("workspace_min_z_m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aurora::tracker
