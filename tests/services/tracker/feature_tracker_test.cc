// The CAD-free tracker on sequences of the project's own sim rig (renderer, depth noise,
// object library, object motion, gaiting fingers): errors against the truth after the
// first-frame alignment, determinism, loss and recovery, the textureless variant.
#include "services/tracker/core/feature_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>

#include "common/config/config_loader.h"
#include "services/tracker/testing/sim_sequence.h"

namespace aurora::tracker {
namespace {

using simseq::PoseErrors;
using simseq::Quantile;
using simseq::SimSegment;
using simseq::SimSequence;
using simseq::SimSequenceOptions;

struct TrackRun {
  std::vector<TrackResult> results;
  std::vector<Eigen::Isometry3d> truth;
  PoseErrors errors;  // tracked frames only
  int lost = 0;
  FeatureTrackerStats stats;
};

config::Rig TestRig() {
  return config::LoadRig(std::string(AURORA_TEST_CONFIG_DIR) + "/rig_calibration.pbtxt");
}

// Tracks the whole sequence with the true mask; `edit` may change frame i's mask first, and
// `edit_removed` may also give the pixels taken to be the hand's (TrackerInput::removed).
TrackRun TrackSequence(
    const SimSequenceOptions& so, const std::string& options_text = "",
    const std::function<void(int, image::Mask8*)>& edit = nullptr,
    const std::function<void(int, image::Mask8*, image::Mask8*)>& edit_removed = nullptr) {
  const config::Rig rig = TestRig();
  config::FeatureTrackerOptions options;
  config::ParseConfigText(options_text, "feature_tracker.pbtxt", &options);
  FeatureTracker dut(options);
  SimSequence seq(rig, so);
  camera::SimFrame f;
  sim::JointVector q;
  TrackRun run;
  for (int i = 0; i < seq.frames(); ++i) {
    seq.Next(&f, &q);
    image::Mask8 mask = f.mask;
    if (edit) edit(i, &mask);
    image::Mask8 removed{mask.width, mask.height, std::vector<uint8_t>(mask.data.size(), 0)};
    if (edit_removed) edit_removed(i, &mask, &removed);
    TrackerInput in;
    in.color = &f.color;
    in.depth = &f.depth;
    in.mask = &mask;
    in.removed = &removed;
    in.camera = rig.camera;
    run.results.push_back(dut.Track(in));
    run.truth.push_back(f.X_CO);
    if (run.results.back().status == TrackStatus::kLost) {
      ++run.lost;
    } else {
      run.errors.Add(run.truth[0], run.results[0].X_CO, f.X_CO, run.results.back().X_CO);
    }
  }
  run.stats = dut.stats();
  return run;
}

void Report(const char* what, const TrackRun& run) {
  const PoseErrors& e = run.errors;
  std::printf(
      "[%s] %zu frames, %d lost, %lld relocalisations, %lld pool keyframes: rotation error "
      "median %.2f p95 %.2f max %.2f deg; translation median %.2f p95 %.2f max %.2f mm\n",
      what, run.results.size(), run.lost, static_cast<long long>(run.stats.relocalisations),
      static_cast<long long>(run.stats.pool_keyframes_added), Quantile(e.rot_deg, 0.5),
      Quantile(e.rot_deg, 0.95), Quantile(e.rot_deg, 1.0), Quantile(e.trans_mm, 0.5),
      Quantile(e.trans_mm, 0.95), Quantile(e.trans_mm, 1.0));
}

// The targets: median <= 2 deg and 2 mm, max <= 5 deg and 5 mm, no frame lost.
void ExpectOnTarget(const TrackRun& run) {
  EXPECT_EQ(run.lost, 0);
  EXPECT_LE(Quantile(run.errors.rot_deg, 0.5), 2.0);
  EXPECT_LE(Quantile(run.errors.trans_mm, 0.5), 2.0);
  EXPECT_LE(Quantile(run.errors.rot_deg, 1.0), 5.0);
  EXPECT_LE(Quantile(run.errors.trans_mm, 1.0), 5.0);
}

TEST(FeatureTrackerTest, TracksTheCubeTurningAboutTwoAxes) {
  SimSequenceOptions so;
  so.object = "cube";
  so.segments = {{sim::Axis::kPosZ, 2}, {sim::Axis::kNegX, 2}};
  const TrackRun run = TrackSequence(so);
  Report("cube +z -x", run);
  ExpectOnTarget(run);
  EXPECT_GE(run.stats.pool_keyframes_added, 4);  // 120 deg of rotation, one per 12 deg
}

TEST(FeatureTrackerTest, TracksThePepperTurningAboutTwoAxes) {
  SimSequenceOptions so;
  so.object = "pepper";
  so.segments = {{sim::Axis::kNegY, 2}, {sim::Axis::kPosZ, 2}};
  const TrackRun run = TrackSequence(so);
  Report("pepper -y +z", run);
  // Before the plausibility check (max_jump_*) a wrong update at frame 112 (22 deg off the
  // prediction) was accepted and the error grew to 43.5 deg; now the targets hold.
  ExpectOnTarget(run);
  EXPECT_GE(run.stats.implausible_updates, 1);
}

TEST(FeatureTrackerTest, RefusesUpdatesThatJumpFromThePrediction) {
  // The cube turns 1 deg a frame: bounds of 0.05 deg (and 0.2 mm) per frame refuse its
  // updates; a refused one that no plausible hypothesis replaces is lost (kLargeResidual) and
  // makes no keyframe. The default bounds (10 deg, 1 cm) lose nothing on the same frames.
  SimSequenceOptions so;
  so.segments = {{sim::Axis::kPosZ, 1}};
  const TrackRun tight =
      TrackSequence(so, "max_jump_rotation_deg: 0.05 max_jump_translation_m: 0.0002");
  Report("cube +z, jump bounds 0.05 deg 0.2 mm", tight);
  // Once lost, the object has turned past the relocalisation's gate around the last tracked
  // pose: later frames may be lost for too few inliers instead.
  EXPECT_GT(tight.lost, 0);
  EXPECT_GE(tight.stats.implausible_updates, 1);
  bool first = true;
  for (size_t i = 0; i < tight.results.size(); ++i) {
    if (tight.results[i].status != TrackStatus::kLost) continue;
    if (first) {
      EXPECT_EQ(tight.results[i].lost_reason, LostReason::kLargeResidual) << i;
    }
    first = false;
    EXPECT_NE(tight.results[i].lost_reason, LostReason::kMaskTooSmall) << i;
    EXPECT_FALSE(tight.results[i].pool_keyframe_added) << i;
  }
  const TrackRun normal = TrackSequence(so);
  EXPECT_EQ(normal.lost, 0);
  EXPECT_EQ(normal.stats.implausible_updates, 0);
}

TEST(FeatureTrackerTest, TheFirstFrameDefinesOWithIdentityRotationAtTheVisibleCentroid) {
  SimSequenceOptions so;
  so.segments = {{sim::Axis::kPosZ, 0.1}};
  const TrackRun run = TrackSequence(so);
  const Eigen::Isometry3d& X0 = run.results[0].X_CO;
  EXPECT_EQ(run.results[0].status, TrackStatus::kTracking);
  EXPECT_TRUE(X0.linear().isApprox(Eigen::Matrix3d::Identity(), 0));
  // The visible centroid lies between the cube's centre and its seen faces: inside it, in
  // front of the centre (towards the camera).
  const Eigen::Vector3d c = run.truth[0].translation();
  EXPECT_LT((X0.translation() - c).norm(), 0.025);
  EXPECT_LT(X0.translation().z(), c.z());
}

// User meshes are in their own units (docs/meshes/torus.obj is 2.7 across): the sequence
// scales them as `aurora-run --object-size-m` does. Unscaled, the 2.7 m torus filled the view
// and the bench lost it on every frame (the cause of "torus and hex_prism lost on every
// frame"); at 7 cm it is tracked, though not to the issue's accuracy (measured: 0 lost,
// rotation median 7.5 deg, max 20 deg, translation max 5.0 mm; the README's table).
TEST(FeatureTrackerTest, TracksAUserMeshScaledToItsSize) {
  SimSequenceOptions so;
  so.object = std::string(AURORA_TEST_CONFIG_DIR) + "/../docs/meshes/torus.obj";
  so.object_size_m = 0.07;
  so.segments = {{sim::Axis::kPosZ, 2}};
  const TrackRun run = TrackSequence(so);
  Report("torus.obj at 7 cm, +z", run);
  EXPECT_LE(run.lost, 3);
  EXPECT_LE(Quantile(run.errors.rot_deg, 0.5), 10.0);
  EXPECT_LE(Quantile(run.errors.trans_mm, 0.5), 2.0);
}

// pool_iterations_per_frame: the pool optimisation is built in the keyframe's frame and
// solved a slice a frame after it: the same input gives the same poses, the frame that adds
// a keyframe no longer carries the solve, and the cube stays on the targets.
TEST(FeatureTrackerTest, PoolOptimisationInSlicesIsDeterministicAndOnTarget) {
  SimSequenceOptions so;
  so.object = "cube";
  so.segments = {{sim::Axis::kPosZ, 2}, {sim::Axis::kNegX, 2}};
  const std::string sliced =
      "pool_iterations_per_frame: 1 pool_max_feature_residuals_per_pair: 60 "
      "pool_max_dense_residuals_per_pair: 60 dense_max_distance_m: 0.003";
  const TrackRun a = TrackSequence(so, sliced);
  Report("cube +z -x, pool in slices", a);
  ExpectOnTarget(a);
  const TrackRun b = TrackSequence(so, sliced);
  ASSERT_EQ(a.results.size(), b.results.size());
  int slices = 0;
  for (size_t i = 0; i < a.results.size(); ++i) {
    ASSERT_EQ(a.results[i].X_CO.matrix(), b.results[i].X_CO.matrix()) << "frame " << i;
    slices += !a.results[i].pool_keyframe_added && a.results[i].pool_optimisation_ms > 0 ? 1 : 0;
  }
  EXPECT_GE(slices, 10);  // the solve ran in frames that added no keyframe
}

// pool_join_frames: the joint pool optimisation on a worker thread, joined 3 frames after
// its keyframe. Two runs give bit-identical poses (the join frame is fixed, whatever the
// worker's speed), each job is joined in a later frame than its keyframe's (which reports
// the worker's CPU time), and the cube stays on the targets.
TEST(FeatureTrackerTest, PoolOptimisationOnAWorkerIsDeterministicAndOffTheFramePath) {
  SimSequenceOptions so;
  so.object = "cube";
  so.segments = {{sim::Axis::kPosZ, 2}, {sim::Axis::kNegX, 2}};
  const std::string worker = "pool_size: 64 pool_window_keyframes: 6 pool_join_frames: 3";
  const TrackRun a = TrackSequence(so, worker);
  Report("cube +z -x, pool on a worker", a);
  ExpectOnTarget(a);
  const TrackRun b = TrackSequence(so, worker);
  ASSERT_EQ(a.results.size(), b.results.size());
  int joins = 0, keyframes = 0;
  for (size_t i = 0; i < a.results.size(); ++i) {
    ASSERT_EQ(a.results[i].X_CO.matrix(), b.results[i].X_CO.matrix()) << "frame " << i;
    keyframes += i > 0 && a.results[i].pool_keyframe_added ? 1 : 0;
    joins += !a.results[i].pool_keyframe_added && a.results[i].pool_optimisation_ms > 0 ? 1 : 0;
  }
  EXPECT_GE(keyframes, 5);
  EXPECT_GE(joins, keyframes - 1);  // each job but perhaps the last joined in a later frame
  EXPECT_EQ(a.stats.pool_optimisations, keyframes);
}

// The symmetry-aware error (PoseErrors with a symmetry axis): a turn about the axis is no
// error, a tilt of it is all error, and the error axis is measured against the axis in O.
TEST(FeatureTrackerTest, SymmetryAwareErrorIgnoresTurnsAboutTheAxisOnly) {
  Eigen::Isometry3d X_true0 = Eigen::Isometry3d::Identity();
  X_true0.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  X_true0.translation() = Eigen::Vector3d(0.01, -0.02, 0.55);
  // O differs from the object frame (as the tracker's does): a rotation about x.
  Eigen::Isometry3d X_OtrueO = Eigen::Isometry3d::Identity();
  X_OtrueO.linear() = Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitX()).matrix();
  const Eigen::Isometry3d X_est0 = X_true0 * X_OtrueO;
  const Eigen::Isometry3d X_true = X_true0;
  const auto turn = [](const Eigen::Vector3d& axis, double deg) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(deg * M_PI / 180, axis).matrix();
    return T;
  };
  PoseErrors e;
  e.set_symmetry_axis(Eigen::Vector3d::UnitZ());
  // 30 deg about the object's z (its symmetry axis), then 30 deg about its x.
  e.Add(X_true0, X_est0, X_true, X_true * turn(Eigen::Vector3d::UnitZ(), 30) * X_OtrueO);
  e.Add(X_true0, X_est0, X_true, X_true * turn(Eigen::Vector3d::UnitX(), 30) * X_OtrueO);
  ASSERT_EQ(e.rot_sym_deg.size(), 2u);
  EXPECT_NEAR(e.rot_deg[0], 30, 1e-6);
  EXPECT_NEAR(e.rot_sym_deg[0], 0, 1e-4);
  EXPECT_NEAR(e.axis_angle_deg[0], 0, 1e-4);
  EXPECT_NEAR(e.rot_deg[1], 30, 1e-6);
  EXPECT_NEAR(e.rot_sym_deg[1], 30, 1e-4);
  EXPECT_NEAR(e.axis_angle_deg[1], 90, 1e-4);
}

// pool_window_keyframes: when a keyframe joins, only it and its nearest keyframes in
// rotation move; every other keyframe keeps its pose bit for bit, the window does move, and
// the cube stays on the targets with a pool that keeps every view.
TEST(FeatureTrackerTest, PoolWindowMovesOnlyTheNewKeyframesNeighbours) {
  SimSequenceOptions so;
  so.object = "cube";
  so.segments = {{sim::Axis::kPosZ, 3}};
  const config::Rig rig = TestRig();
  config::FeatureTrackerOptions options;
  config::ParseConfigText("pool_size: 64 pool_window_keyframes: 3", "test", &options);
  FeatureTracker dut(options);
  SimSequence seq(rig, so);
  camera::SimFrame f;
  sim::JointVector q;
  PoseErrors errors;
  Eigen::Isometry3d X_true0, X_est0;
  int lost = 0, windows_checked = 0, moved_in_window = 0;
  for (int i = 0; i < seq.frames(); ++i) {
    seq.Next(&f, &q);
    const std::vector<FeatureTracker::PoolKeyframe> before = dut.pool_keyframes();
    TrackerInput in;
    in.color = &f.color;
    in.depth = &f.depth;
    in.mask = &f.mask;
    in.camera = rig.camera;
    const TrackResult r = dut.Track(in);
    if (i == 0) {
      X_true0 = f.X_CO;
      X_est0 = r.X_CO;
    }
    if (r.status == TrackStatus::kLost) {
      ++lost;
      continue;
    }
    errors.Add(X_true0, X_est0, f.X_CO, r.X_CO);
    const std::vector<FeatureTracker::PoolKeyframe> after = dut.pool_keyframes();
    if (!r.pool_keyframe_added || before.size() < 3) continue;  // a window from 4 on
    ASSERT_EQ(after.size(), before.size() + 1);                 // nothing evicted from a pool of 64
    // The window: the new keyframe and the 2 keyframes nearest to it in rotation.
    const Eigen::Matrix3d R_new = after.back().X_CO.linear();
    std::vector<std::pair<double, size_t>> by_angle;
    for (size_t k = 0; k < before.size(); ++k) {
      by_angle.emplace_back(Eigen::AngleAxisd(R_new.transpose() * before[k].X_CO.linear()).angle(),
                            k);
    }
    std::sort(by_angle.begin(), by_angle.end());
    for (size_t n = 0; n < by_angle.size(); ++n) {
      const size_t k = by_angle[n].second;
      ASSERT_EQ(after[k].frame, before[k].frame);
      const bool same = after[k].X_CO.matrix() == before[k].X_CO.matrix();
      if (n < 2 && k != 0) {
        moved_in_window += same ? 0 : 1;
      } else {
        EXPECT_TRUE(same) << "keyframe of frame " << before[k].frame << " moved outside the window";
      }
    }
    ++windows_checked;
  }
  std::printf(
      "[cube +z 3 s, window 3] %d windows checked, %d keyframes moved in them; rotation "
      "median %.2f max %.2f deg, translation median %.2f max %.2f mm, %d lost\n",
      windows_checked, moved_in_window, Quantile(errors.rot_deg, 0.5),
      Quantile(errors.rot_deg, 1.0), Quantile(errors.trans_mm, 0.5), Quantile(errors.trans_mm, 1.0),
      lost);
  EXPECT_GE(windows_checked, 3);  // 90 deg at one keyframe per 12 deg: ~8 keyframes
  EXPECT_GE(moved_in_window, windows_checked);
  EXPECT_EQ(lost, 0);
  EXPECT_LE(Quantile(errors.rot_deg, 0.5), 2.0);
  EXPECT_LE(Quantile(errors.trans_mm, 0.5), 2.0);
  EXPECT_LE(Quantile(errors.rot_deg, 1.0), 5.0);
  EXPECT_LE(Quantile(errors.trans_mm, 1.0), 5.0);
}

TEST(FeatureTrackerTest, TheSameInputTwiceGivesBitIdenticalPoses) {
  SimSequenceOptions so;
  so.segments = {{sim::Axis::kNegY, 1.5}};
  const TrackRun a = TrackSequence(so);
  const TrackRun b = TrackSequence(so);
  ASSERT_EQ(a.results.size(), b.results.size());
  for (size_t i = 0; i < a.results.size(); ++i) {
    ASSERT_EQ(a.results[i].X_CO.matrix(), b.results[i].X_CO.matrix()) << "frame " << i;
    ASSERT_EQ(a.results[i].inliers, b.results[i].inliers) << "frame " << i;
  }
  // Another RANSAC seed is another computation (not necessarily a worse one).
  const TrackRun c = TrackSequence(so, "seed: 2");
  bool differs = false;
  for (size_t i = 0; i < a.results.size(); ++i)
    differs = differs || a.results[i].X_CO.matrix() != c.results[i].X_CO.matrix();
  EXPECT_TRUE(differs);
}

TEST(FeatureTrackerTest, DeclaresLossWhileTheMaskIsEmptyAndRelocalisesAfter) {
  SimSequenceOptions so;
  so.segments = {{sim::Axis::kPosZ, 3}};
  // Frames 40-54 (half a second, 15 degrees of rotation) without a mask.
  const TrackRun run = TrackSequence(so, "", [](int i, image::Mask8* m) {
    if (i >= 40 && i < 55) std::fill(m->data.begin(), m->data.end(), 0);
  });
  Report("cube +z, no mask for frames 40-54", run);
  for (int i = 40; i < 55; ++i) {
    EXPECT_EQ(run.results[i].status, TrackStatus::kLost) << i;
    EXPECT_EQ(run.results[i].lost_reason, LostReason::kMaskTooSmall) << i;
    EXPECT_FALSE(run.results[i].pool_keyframe_added) << i;
  }
  EXPECT_EQ(run.results[55].status, TrackStatus::kRecovered);
  EXPECT_EQ(run.stats.relocalisations, 1);
  EXPECT_EQ(run.lost, 15);
  EXPECT_LE(Quantile(run.errors.rot_deg, 1.0), 5.0);
  EXPECT_LE(Quantile(run.errors.trans_mm, 1.0), 5.0);
}

// relocalise_min_view_agreement: the relocalised pose after the loss above is checked against
// the view (the nearest keyframes' points moved by it land on the mask at the frame's depth):
// the right pose agrees and is accepted; with a bar above what it reaches it is refused and
// the frame stays lost (no keyframe from it).
TEST(FeatureTrackerTest, RelocalisedPoseIsCheckedAgainstTheView) {
  SimSequenceOptions so;
  so.segments = {{sim::Axis::kPosZ, 2}};
  const auto hide = [](int i, image::Mask8* m) {
    if (i >= 40 && i < 55) std::fill(m->data.begin(), m->data.end(), 0);
  };
  const TrackRun run = TrackSequence(so, "relocalise_min_view_agreement: 0.6", hide);
  Report("cube +z, no mask for frames 40-54, view check 0.6", run);
  ASSERT_EQ(run.results[55].status, TrackStatus::kRecovered);
  const double agreement = run.results[55].view_agreement;
  EXPECT_GE(agreement, 0.6);
  EXPECT_LE(agreement, 1.0);
  EXPECT_EQ(run.stats.relocalisations, 1);
  EXPECT_EQ(run.stats.relocalisations_refused, 0);
  EXPECT_LE(Quantile(run.errors.rot_deg, 1.0), 5.0);
  ASSERT_LT(agreement, 0.99);
  const TrackRun strict = TrackSequence(so, "relocalise_min_view_agreement: 0.99", hide);
  EXPECT_EQ(strict.results[55].status, TrackStatus::kLost);
  EXPECT_EQ(strict.results[55].lost_reason, LostReason::kLargeResidual);
  EXPECT_FALSE(strict.results[55].pool_keyframe_added);
  EXPECT_GE(strict.stats.relocalisations_refused, 1);
  EXPECT_GT(strict.lost, run.lost);
}

// view_neutral_removed: the relocalisation frame's mask loses its left 40 % to a "finger"
// (the hand's pixels, TrackerInput::removed). The right pose's points that land there count
// against it without the option (refused), neither way with it (accepted, on target);
// the same cut not marked as the hand's still counts against.
TEST(FeatureTrackerTest, ViewCheckIsNeutralWherePixelsWereRemovedAsTheHand) {
  SimSequenceOptions so;
  so.segments = {{sim::Axis::kPosZ, 2}};
  const auto cut = [](bool mark) {
    return [mark](int i, image::Mask8* m, image::Mask8* removed) {
      if (i >= 40 && i < 55) std::fill(m->data.begin(), m->data.end(), 0);
      if (i != 55) return;
      int u0 = m->width, u1 = -1;
      for (int v = 0; v < m->height; ++v) {
        for (int u = 0; u < m->width; ++u) {
          if (m->data[static_cast<size_t>(v) * m->width + u] == 0) continue;
          u0 = std::min(u0, u);
          u1 = std::max(u1, u);
        }
      }
      const int mid = u0 + 2 * (u1 - u0) / 5;
      for (int v = 0; v < m->height; ++v) {
        for (int u = 0; u < mid; ++u) {
          const size_t k = static_cast<size_t>(v) * m->width + u;
          if (m->data[k] == 0) continue;
          m->data[k] = 0;
          if (mark) removed->data[k] = 255;
        }
      }
    };
  };
  // The bar between what the right pose reaches with and without the option (0.42 / 0.27 when
  // written; on the full mask it passes 0.6: RelocalisedPoseIsCheckedAgainstTheView).
  const std::string check = "relocalise_min_view_agreement: 0.35 relocalise_min_inliers: 15 ";
  const TrackRun against = TrackSequence(so, check, nullptr, cut(true));
  const TrackRun neutral =
      TrackSequence(so, check + "view_neutral_removed: true", nullptr, cut(true));
  const TrackRun unmarked =
      TrackSequence(so, check + "view_neutral_removed: true", nullptr, cut(false));
  Report("cube +z, frame 55 cut 40 % as the hand's, neutral", neutral);
  std::printf(
      "view agreement at frame 55: against %.3f (refused %d), neutral %.3f, unmarked %.3f\n",
      against.results[55].view_agreement, against.results[55].view_refused ? 1 : 0,
      neutral.results[55].view_agreement, unmarked.results[55].view_agreement);
  ASSERT_EQ(neutral.results[55].status, TrackStatus::kRecovered);
  EXPECT_GE(neutral.results[55].view_agreement, 0.35);
  EXPECT_LE(Quantile(neutral.errors.rot_deg, 1.0), 5.0);
  EXPECT_LE(Quantile(neutral.errors.trans_mm, 1.0), 5.0);
  // Without the option the same right pose is refused; the unmarked cut agrees as little.
  EXPECT_TRUE(against.results[55].view_refused);
  EXPECT_EQ(against.results[55].status, TrackStatus::kLost);
  EXPECT_LT(against.results[55].view_agreement, 0.35);
  EXPECT_TRUE(unmarked.results[55].view_refused);
  EXPECT_LT(unmarked.results[55].view_agreement, neutral.results[55].view_agreement - 0.1);
}

// relocalise_near_views: after the mask is gone for 25 frames while the cube turns (25 deg),
// the views next to the last tracked one relocalise it with the predicted pose as the prior
// (on target). The bars are the near and far ones: with no hypothesis counted as near (a
// 0.1 deg bound) and a far bar above any count, the frame stays lost.
TEST(FeatureTrackerTest, RelocalisesAgainstTheViewsNextToTheLastTrackedOne) {
  SimSequenceOptions so;
  so.segments = {{sim::Axis::kPosZ, 3}};
  const auto hide = [](int i, image::Mask8* m) {
    if (i >= 40 && i < 65) std::fill(m->data.begin(), m->data.end(), 0);
  };
  const std::string near =
      "relocalise_near_views: true relocalise_extrapolate: true relocalise_near_min_inliers: 12 ";
  const TrackRun run = TrackSequence(so, near, hide);
  Report("cube +z, no mask for frames 40-64, near views", run);
  ASSERT_EQ(run.results[65].status, TrackStatus::kRecovered);
  EXPECT_EQ(run.stats.relocalisations, 1);
  EXPECT_EQ(run.lost, 25);
  EXPECT_LE(Quantile(run.errors.rot_deg, 1.0), 5.0);
  EXPECT_LE(Quantile(run.errors.trans_mm, 1.0), 5.0);
  const TrackRun again = TrackSequence(so, near, hide);
  ASSERT_EQ(again.results.size(), run.results.size());
  for (size_t i = 0; i < run.results.size(); ++i) {
    ASSERT_TRUE(again.results[i].X_CO.isApprox(run.results[i].X_CO, 0)) << i;
  }
  const TrackRun none =
      TrackSequence(so,
                    near +
                        "relocalise_near_rotation_deg: 0.1 relocalise_near_translation_m: 0.0001 "
                        "relocalise_far_min_inliers: 10000",
                    hide);
  EXPECT_EQ(none.results[65].status, TrackStatus::kLost);
  EXPECT_EQ(none.stats.relocalisations, 0);
}

TEST(FeatureTrackerTest, TexturelessVariantIsReported) {
  // Uniform albedo: only shading edges and the dense depth term are left. Expected to
  // degrade; this reports how much and asks only that frames it calls tracked are not wild.
  SimSequenceOptions so;
  so.object = "cube";
  so.uniform_albedo = true;
  so.segments = {{sim::Axis::kPosZ, 2}, {sim::Axis::kNegX, 2}};
  const TrackRun run = TrackSequence(so);
  Report("textureless cube +z -x", run);
  EXPECT_LE(Quantile(run.errors.rot_deg, 0.5), 10.0);
}

TEST(FeatureTrackerTest, RefusesImagesOfDifferentSizes) {
  config::FeatureTrackerOptions options;
  FeatureTracker dut(options);
  const config::Rig rig = TestRig();
  image::Rgb8 color{
      rig.camera.width_px, rig.camera.height_px,
      std::vector<uint8_t>(static_cast<size_t>(rig.camera.width_px) * rig.camera.height_px * 3)};
  image::Depth16 depth{320, 288, std::vector<uint16_t>(320 * 288)};
  image::Mask8 mask{rig.camera.width_px, rig.camera.height_px,
                    std::vector<uint8_t>(color.data.size() / 3)};
  TrackerInput in;
  in.color = &color;
  in.depth = &depth;
  in.mask = &mask;
  in.camera = rig.camera;
  try {
    dut.Track(in);
    FAIL() << "no error";
  } catch (const image::ImageError& e) {
    EXPECT_NE(std::string(e.what()).find("depth 320x288"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aurora::tracker
