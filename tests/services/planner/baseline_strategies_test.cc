// The baseline strategies: random, volumetric-ig, pb-nbv (and the views they predict).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/config/config_loader.h"
#include "common/config/rig_calibration.h"
#include "common/geometry/angles.h"
#include "services/planner/core/occupancy_grid.h"
#include "services/planner/core/pb_nbv.h"
#include "services/planner/core/predicted_views.h"
#include "services/planner/core/random_strategy.h"
#include "services/planner/core/strategy.h"
#include "services/planner/core/volumetric_ig.h"

namespace aurora::planner {
namespace {

using geometry::kPi;

constexpr double kRadius_m = 0.04;
constexpr size_t kNegX = 0, kNegY = 1, kPosZ = 2;  // indices into kActions

// Near-uniform points on the sphere (a Fibonacci lattice).
std::vector<Eigen::Vector3f> SpherePoints(int count, double radius_m) {
  std::vector<Eigen::Vector3f> out;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / count;
    const double rho = std::sqrt(1.0 - z * z);
    out.emplace_back(
        (radius_m * Eigen::Vector3d(rho * std::cos(golden * i), rho * std::sin(golden * i), z))
            .cast<float>());
  }
  return out;
}

class BaselineStrategiesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    input_.X_WC =
        config::LoadRig(std::string(AURORA_TEST_CONFIG_DIR) + "/rig_calibration.pbtxt").X_WC;
    input_.X_WO = Eigen::Isometry3d::Identity();
    input_.segment_rotation_rad = kPi;  // planner.pbtxt: 30 deg/s for 6 s
  }
  // The sphere as seen from the camera at the start: the points that face it, each with its
  // line of sight to the camera.
  void HalfObservedSphere() {
    const Eigen::Vector3f c_O = CurrentCamera_O(input_).translation().cast<float>();
    for (const Eigen::Vector3f& p : SpherePoints(20000, kRadius_m)) {
      if (p.dot(c_O - p) <= 0) continue;
      input_.points_O.push_back(p);
      input_.view_dirs_O.push_back((c_O - p).normalized());
    }
  }
  // Every side seen (from outside, along the normals).
  void FullyObservedSphere() {
    input_.points_O = SpherePoints(20000, kRadius_m);
    input_.view_dirs_O.clear();
    for (const Eigen::Vector3f& p : input_.points_O) input_.view_dirs_O.push_back(p.normalized());
  }
  PlanningInput input_;
};

void ExpectFiniteNonNegative(const Decision& d) {
  for (float s : d.scores) {
    EXPECT_TRUE(std::isfinite(s));
    EXPECT_GE(s, 0.0f);
  }
}

// The camera looks along about +y_W. A half turn about -y (nearly its viewing axis) shows the
// same face again, from a little below; half turns about -x or +z turn the unseen back
// towards the camera: both must score `factor` times more than -y (-y still sees a sliver of
// the shadow past the silhouette from its tilted views, so its score is not zero).
void ExpectBackRevealingActionsWin(const Decision& d, const std::string& what, float factor) {
  SCOPED_TRACE(what);
  ExpectFiniteNonNegative(d);
  EXPECT_GT(d.scores[kNegX], factor * d.scores[kNegY]);
  EXPECT_GT(d.scores[kPosZ], factor * d.scores[kNegY]);
  EXPECT_NE(d.action, sim::Axis::kNegY);
  EXPECT_EQ(d.scores[d.action == sim::Axis::kNegX ? kNegX : kPosZ],
            std::max(d.scores[kNegX], d.scores[kPosZ]));
  EXPECT_NEAR(d.nbv_dir_O.norm(), 1.0, 1e-6);
}

// The strategy with its default options (views swept over the segment) and with the end view
// only: the back-revealing actions win by these factors.
template <class Strategy, class Options>
void ExpectSweepAndEndViewRevealTheBack(const PlanningInput& input, float sweep_factor,
                                        float end_view_factor) {
  ExpectBackRevealingActionsWin(Strategy().Plan(input), "segment sweep", sweep_factor);
  Options end_view_only;
  end_view_only.set_views_per_segment(1);
  ExpectBackRevealingActionsWin(Strategy(end_view_only).Plan(input), "end view", end_view_factor);
}

TEST_F(BaselineStrategiesTest, PredictedCameraOrbitsTheObjectTheOtherWay) {
  const Eigen::Vector3d p_WC = input_.X_WC.translation();  // (0, -0.55, 0.10)
  // X_WO = I, half turns: about x (y, z flip), about z (x, y flip), about y (x, z flip).
  const auto end_O = [&](sim::Axis axis) {
    return PredictedCameraPoses_O(input_, axis, 1).back().translation();
  };
  EXPECT_TRUE(end_O(sim::Axis::kNegX).isApprox(Eigen::Vector3d(0, -p_WC.y(), -p_WC.z()), 1e-9));
  EXPECT_TRUE(end_O(sim::Axis::kPosZ).isApprox(Eigen::Vector3d(0, -p_WC.y(), p_WC.z()), 1e-9));
  EXPECT_TRUE(end_O(sim::Axis::kNegY).isApprox(Eigen::Vector3d(0, p_WC.y(), -p_WC.z()), 1e-9));

  // A quarter turn of the object by +90 deg about +z moves the camera by -90 deg in O; the
  // object turned in W then sees the camera where it is.
  input_.segment_rotation_rad = kPi / 2;
  input_.X_WO.translation() = Eigen::Vector3d(0.01, 0.02, 0.05);
  input_.X_WO.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  const std::vector<Eigen::Isometry3d> X_OC = PredictedCameraPoses_O(input_, sim::Axis::kPosZ, 2);
  ASSERT_EQ(X_OC.size(), 2u);
  for (size_t k = 0; k < X_OC.size(); ++k) {
    Eigen::Isometry3d X_WO_after = input_.X_WO;
    X_WO_after.linear() = Eigen::AngleAxisd((k + 1) * kPi / 4, Eigen::Vector3d::UnitZ()).matrix() *
                          input_.X_WO.linear();
    EXPECT_TRUE((X_WO_after * X_OC[k]).isApprox(input_.X_WC, 1e-9)) << k;
  }
  input_.X_WO = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(PredictedCameraPoses_O(input_, sim::Axis::kPosZ, 1)
                  .back()
                  .translation()
                  .isApprox(Eigen::Vector3d(p_WC.y(), -p_WC.x(), p_WC.z()), 1e-9));
}

TEST_F(BaselineStrategiesTest, CameraTrackRecordsEachStepAndTheSegmentBetween) {
  CameraTrack track(4);
  input_.step = 0;
  track.Observe(input_);
  track.Chose(input_, sim::Axis::kPosZ);
  ASSERT_EQ(track.centres_O().size(), 1u);
  // The half turn about +z happened: the object is turned, the camera now behind it in O.
  input_.step = 1;
  input_.X_WO.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).matrix();
  track.Observe(input_);
  const std::vector<Eigen::Vector3d>& c = track.centres_O();
  ASSERT_EQ(c.size(), 5u);  // the start, 3 views along the segment, the camera now
  const Eigen::Vector3d p_WC = input_.X_WC.translation();
  // A quarter of the way round (the object at +90 deg about z, the camera at -90 deg in O).
  EXPECT_TRUE(c[2].isApprox(Eigen::Vector3d(p_WC.y(), -p_WC.x(), p_WC.z()), 1e-9));
  EXPECT_TRUE(c[4].isApprox(CurrentCamera_O(input_).translation(), 1e-12));
  EXPECT_TRUE(c[4].isApprox(Eigen::Vector3d(-p_WC.x(), -p_WC.y(), p_WC.z()), 1e-9));
  for (const Eigen::Vector3d& x : c) EXPECT_NEAR(x.norm(), p_WC.norm(), 1e-9);
  input_.step = 0;  // a new episode
  track.Observe(input_);
  EXPECT_EQ(track.centres_O().size(), 1u);
}

TEST_F(BaselineStrategiesTest,
       GridMarksPointsOccupiedWhatTheCameraSawThroughFreeAndTheBackUnknown) {
  HalfObservedSphere();
  const OccupancyGrid grid(input_.points_O, input_.view_dirs_O,
                           CurrentCamera_O(input_).translation(), config::OccupancyGridOptions{});
  EXPECT_EQ(grid.n(), 64);
  using Cell = OccupancyGrid::Cell;
  EXPECT_EQ(grid.at(grid.CellOf(input_.points_O[0].cast<double>())), Cell::kOccupied);
  const Eigen::Vector3d towards_camera = CurrentCamera_O(input_).translation().normalized();
  EXPECT_EQ(grid.at(grid.CellOf(1.5 * kRadius_m * towards_camera)), Cell::kFree);
  EXPECT_EQ(grid.at(grid.CellOf(-1.5 * kRadius_m * towards_camera)), Cell::kUnknown);
  EXPECT_EQ(grid.at(grid.CellOf(Eigen::Vector3d::Zero())), Cell::kUnknown);  // inside
  EXPECT_GT(grid.Count(Cell::kOccupied), 500);
  // Beside the object, where no line of sight from a point passes: free by space carving
  // from the camera centre the view directions give back (the camera now, here).
  EXPECT_EQ(grid.at(grid.CellOf(Eigen::Vector3d(1.5 * kRadius_m, 0, 0))), Cell::kFree);
  // Every view direction points at the camera now: the centre they give back is that one,
  // and a recorded copy of it is not kept twice.
  EXPECT_EQ(grid.carving_cameras_O().size(), 1u);
  const OccupancyGrid tracked(input_.points_O, input_.view_dirs_O,
                              CurrentCamera_O(input_).translation(), config::OccupancyGridOptions{},
                              {CurrentCamera_O(input_).translation(), Eigen::Vector3d(0, 0.6, 0)});
  EXPECT_EQ(tracked.carving_cameras_O().size(), 2u);
  EXPECT_EQ(tracked.at(tracked.CellOf(-1.5 * kRadius_m * towards_camera)), Cell::kFree);
}

TEST_F(BaselineStrategiesTest, RandomIsDeterministicPerSeedAndCoversEveryAction) {
  RandomStrategy a, b;
  std::vector<sim::Axis> first, again, other;
  for (int step = 0; step < 60; ++step) {
    input_.step = step;
    input_.seed = 7;
    const Decision d = a.Plan(input_);
    first.push_back(d.action);
    again.push_back(b.Plan(input_).action);
    for (size_t i = 0; i < kActions.size(); ++i) {
      EXPECT_EQ(d.scores[i], kActions[i] == d.action ? 1.0f : 0.0f);
    }
    input_.seed = 8;
    other.push_back(a.Plan(input_).action);
  }
  EXPECT_EQ(first, again);
  EXPECT_NE(first, other);
  EXPECT_EQ(std::set<sim::Axis>(first.begin(), first.end()).size(), 3u);
  EXPECT_EQ(std::set<sim::Axis>(other.begin(), other.end()).size(), 3u);
  // Asked again for an earlier step, the same answer (no hidden state).
  input_.seed = 7;
  input_.step = 3;
  EXPECT_EQ(a.Plan(input_).action, first[3]);
}

TEST_F(BaselineStrategiesTest, VolumetricIgPrefersTurningTheUnseenSideToTheCamera) {
  HalfObservedSphere();
  ExpectSweepAndEndViewRevealTheBack<VolumetricIgStrategy, config::VolumetricIgOptions>(input_, 3,
                                                                                        3);
  config::VolumetricIgOptions rear_side;
  rear_side.set_rear_side_weight(0.5);
  // Rear-side cells reward looking at the seen face too (the unknown inside lies behind it).
  ExpectBackRevealingActionsWin(VolumetricIgStrategy(rear_side).Plan(input_), "rear side", 1.3f);
}

TEST_F(BaselineStrategiesTest, PbNbvPrefersTurningTheUnseenSideToTheCamera) {
  HalfObservedSphere();
  ExpectSweepAndEndViewRevealTheBack<PbNbvStrategy, config::PbNbvOptions>(input_, 1.8f, 1.4f);
}

TEST_F(BaselineStrategiesTest, FullyObservedSphereLeavesNearlyNothingToGain) {
  HalfObservedSphere();
  VolumetricIgStrategy vig;
  PbNbvStrategy pb;
  const Decision vig_half = vig.Plan(input_), pb_half = pb.Plan(input_);
  FullyObservedSphere();
  const Decision vig_full = vig.Plan(input_), pb_full = pb.Plan(input_);
  ExpectFiniteNonNegative(vig_full);
  ExpectFiniteNonNegative(pb_full);
  const auto max_of = [](const Decision& d) {
    return *std::max_element(d.scores.begin(), d.scores.end());
  };
  ASSERT_GT(max_of(vig_half), 0.0f);
  ASSERT_GT(max_of(pb_half), 0.0f);
  EXPECT_LT(max_of(vig_full), 0.02f * max_of(vig_half));
  EXPECT_LT(max_of(pb_full), 0.02f * max_of(pb_half));
}

TEST_F(BaselineStrategiesTest, WithoutACloudTheFirstActionIsPlusZ) {
  for (const char* name : {"volumetric-ig", "pb-nbv"}) {
    const Decision d = MakeStrategy(name)->Plan(input_);
    EXPECT_EQ(d.action, sim::Axis::kPosZ) << name;
    for (float s : d.scores) EXPECT_EQ(s, 0.0f) << name;
  }
}

TEST_F(BaselineStrategiesTest, EveryNameMakesItsStrategyAndViewDirsMayBeMissing) {
  for (const std::string name : {"random", "volumetric-ig", "pb-nbv"}) {
    const std::vector<std::string> names = StrategyNames();
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
    EXPECT_EQ(MakeStrategy(name)->name(), name);
  }
  // Without view directions, the lines of sight run to the camera now: the same answer as
  // with them (they point there), up to rounding.
  HalfObservedSphere();
  const Decision with = VolumetricIgStrategy().Plan(input_);
  input_.view_dirs_O.clear();
  const Decision without = VolumetricIgStrategy().Plan(input_);
  EXPECT_EQ(with.action, without.action);
  for (size_t i = 0; i < kActions.size(); ++i) {
    EXPECT_NEAR(with.scores[i], without.scores[i], 0.01 * with.scores[i] + 1) << i;
  }
}

TEST_F(BaselineStrategiesTest, TheBaselinesOptionsComeFromThePlannerConfig) {
  // The defaults the strategies had as C++ structs, now in planner_options.proto.
  const config::VolumetricIgOptions vig;
  EXPECT_EQ(vig.rays_per_side(), 64);
  EXPECT_EQ(vig.views_per_segment(), 3);
  EXPECT_EQ(vig.rear_side_weight(), 0.0);
  const config::PbNbvOptions pb;
  EXPECT_EQ(pb.cluster_cells(), 4);
  EXPECT_EQ(pb.image_px(), 64);
  EXPECT_EQ(pb.ellipse_sigma(), 2.0);
  EXPECT_EQ(pb.views_per_segment(), 3);
  const config::OccupancyGridOptions grid;
  EXPECT_EQ(grid.cells_per_side(), 64);
  EXPECT_EQ(grid.padding(), 0.5);
  EXPECT_EQ(grid.min_side_m(), 0.02);
  EXPECT_EQ(grid.carving_direction_bins(), 64);
  EXPECT_EQ(grid.max_carving_views(), 24);
  EXPECT_EQ(grid.min_carving_share(), 0.005);

  // MakeStrategy hands each baseline its block of PlannerOptions.
  config::PlannerOptions options;
  config::ParseConfigText(
      "strategy: \"volumetric-ig\" budget_s: 30 segment_duration_s: 6\n"
      "volumetric_ig { views_per_segment: 1 grid { cells_per_side: 32 } }\n"
      "pb_nbv { views_per_segment: 1 image_px: 48 }\n",
      "planner", &options);
  HalfObservedSphere();
  const Decision vig_configured = MakeStrategy("volumetric-ig", options)->Plan(input_);
  const Decision vig_direct = VolumetricIgStrategy(options.volumetric_ig()).Plan(input_);
  const Decision vig_default = VolumetricIgStrategy().Plan(input_);
  const Decision pb_configured = MakeStrategy("pb-nbv", options)->Plan(input_);
  const Decision pb_direct = PbNbvStrategy(options.pb_nbv()).Plan(input_);
  const Decision pb_default = PbNbvStrategy().Plan(input_);
  EXPECT_EQ(vig_configured.scores, vig_direct.scores);
  EXPECT_NE(vig_configured.scores, vig_default.scores);
  EXPECT_EQ(pb_configured.scores, pb_direct.scores);
  EXPECT_NE(pb_configured.scores, pb_default.scores);
}

TEST_F(BaselineStrategiesTest, EveryListedNameMakesItsStrategyAndNoOtherDoes) {
  const std::vector<std::string> names = StrategyNames();
  ASSERT_EQ(names.size(), 13u);
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size());
  for (const std::string& name : names) EXPECT_EQ(MakeStrategy(name)->name(), name);
  try {
    MakeStrategy("ray-gpis-no-everything");
    ADD_FAILURE() << "an unknown name made a strategy";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'ray-gpis-no-everything'"), std::string::npos) << what;
    for (const std::string& name : names) EXPECT_NE(what.find(name), std::string::npos) << name;
  }
}

// "ray-gpis-paper" is the paper's method whatever the config chooses for our options.
TEST(RayGpisPaperTest, IgnoresOurMappingAndRayOptions) {
  PlanningInput in;
  in.step = 1;
  for (int i = 0; i < 4000; ++i) {  // a 4 cm sphere, the upper half unseen
    const double z = 1.0 - (2.0 * i + 1.0) / 4000, rho = std::sqrt(1 - z * z);
    const double phi = kPi * (3.0 - std::sqrt(5.0)) * i;
    if (z > 0) continue;
    const Eigen::Vector3f u(rho * std::cos(phi), rho * std::sin(phi), z);
    in.points_O.push_back(0.04f * u);
    in.view_dirs_O.push_back(u);
  }
  in.X_WO.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 0.4, 0).normalized()).matrix();
  in.X_WC.translation() = Eigen::Vector3d(0, -0.55, 0.1);
  in.segment_rotation_rad = kPi;
  config::PlannerOptions ours;
  ours.mutable_ray_gpis()->set_num_directions(256);
  ours.mutable_ray_gpis()->set_nbv_mapping(config::RayGpisOptions::MAGNITUDE);
  ours.mutable_ray_gpis()->set_ray_origin(config::RayGpisOptions::OUTSIDE_IN);
  ours.mutable_ray_gpis()->set_hit_requires_facing(true);
  ours.mutable_ray_gpis()->set_action_score(config::RayGpisOptions::SWEEP);
  config::PlannerOptions paper;
  paper.mutable_ray_gpis()->set_num_directions(256);
  const Decision a = MakeStrategy("ray-gpis-paper", ours)->Plan(in);
  const Decision b = MakeStrategy("ray-gpis", paper)->Plan(in);
  const Decision c = MakeStrategy("ray-gpis", ours)->Plan(in);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.scores, b.scores);
  EXPECT_EQ(a.nbv_dir_O, b.nbv_dir_O);
  EXPECT_NE(c.scores, b.scores);  // the options do change what "ray-gpis" computes
}

}  // namespace
}  // namespace aurora::planner
