#include "services/planner/core/ray_gpis.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/config/config_loader.h"
#include "common/geometry/angles.h"
#include "common/mesh/object_library.h"
#include "common/mesh/surface_sampling.h"

namespace aurora::planner {
namespace {

using geometry::DegToRad;
using geometry::kPi;
using geometry::kTwoPi;
using geometry::RadToDeg;

constexpr double kRadius = 0.04;

// A sampled sphere of radius 4 cm around `centre`, points with z > z_cut (a fraction of the
// radius) removed: the unobserved cap.
std::vector<Eigen::Vector3f> Sphere(int n, double z_cut = 2.0,
                                    const Eigen::Vector3d& centre = Eigen::Vector3d::Zero()) {
  std::vector<Eigen::Vector3f> p;
  for (const Eigen::Vector3d& u : FibonacciDirections(n)) {
    if (u.z() <= z_cut) p.push_back((centre + kRadius * u).cast<float>());
  }
  return p;
}

class RayGpisTest : public ::testing::Test {
 protected:
  void Configure(const std::string& text) {
    options_ = config::RayGpisOptions();
    config::ParseConfigText(text, "ray_gpis", &options_);
    dut_ = std::make_unique<RayGpis>(options_);
  }
  config::RayGpisOptions options_;
  std::unique_ptr<RayGpis> dut_;
};

TEST_F(RayGpisTest, FibonacciDirectionsAreUnitAndEvenlySpread) {
  const auto u = FibonacciDirections(1024);
  ASSERT_EQ(u.size(), 1024u);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double min_dot_nn = 1;  // the farthest any direction is from its nearest other one
  for (size_t i = 0; i < u.size(); ++i) {
    EXPECT_NEAR(u[i].norm(), 1.0, 1e-12);
    mean += u[i];
    double best = -1;
    for (size_t j = 0; j < u.size(); ++j) {
      if (j != i) best = std::max(best, u[i].dot(u[j]));
    }
    min_dot_nn = std::min(min_dot_nn, best);
  }
  EXPECT_LT((mean / 1024).norm(), 1e-3);
  // Mean spacing sqrt(4 pi / N) = 6.3 deg: no direction is isolated by more than 8 deg.
  EXPECT_GT(min_dot_nn, std::cos(DegToRad(8.0)));
}

TEST_F(RayGpisTest, OrientedBoxCentreOfARotatedBox) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d centre(0.01, -0.02, 0.03);
  std::vector<Eigen::Vector3f> p;
  // A 6 x 3 x 1 cm box's corners and, to bias the mean, many points near one corner.
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d q((i & 1 ? 0.03 : -0.03), (i & 2 ? 0.015 : -0.015),
                            (i & 4 ? 0.005 : -0.005));
    p.push_back((centre + R * q).cast<float>());
  }
  for (int i = 0; i < 50; ++i) p.push_back(p[0]);
  EXPECT_LT((OrientedBoxCentre(p) - centre).norm(), 1e-6);
}

TEST_F(RayGpisTest, InterpolationWeightsAreTheCosineSoftmaxOverTheNeighbourhood) {
  const Eigen::Vector3d u(0, 0, 1);
  const double a1 = 0.2, a2 = 0.5, a3 = 1.2;  // angles to u; a3 is beyond gamma = 0.6
  const std::vector<Eigen::Vector3d> hits = {{std::sin(a1), 0, std::cos(a1)},
                                             {0, std::sin(a2), std::cos(a2)},
                                             {std::sin(a3), 0, std::cos(a3)}};
  std::vector<size_t> H;
  std::vector<double> alpha;
  InterpolationWeights(u, hits, 0.6, 0.08, &H, &alpha);
  ASSERT_EQ(H, (std::vector<size_t>{0, 1}));
  const double e1 = std::exp((std::cos(a1) - 1) / 0.08), e2 = std::exp((std::cos(a2) - 1) / 0.08);
  EXPECT_NEAR(alpha[0], e1 / (e1 + e2), 1e-12);
  EXPECT_NEAR(alpha[1], e2 / (e1 + e2), 1e-12);
  InterpolationWeights(u, {hits[2]}, 0.6, 0.08, &H, &alpha);
  EXPECT_TRUE(H.empty());
  EXPECT_TRUE(alpha.empty());
}

TEST_F(RayGpisTest, ReceptiveFieldWeightsIntegrateTheShellVolume) {
  Configure("rf_rings: 3\nrf_sectors: 5\nrf_radial_samples: 3\ndelta_t: 0.05\ndelta_u_deg: 20");
  Eigen::Matrix3Xd x;
  std::vector<double> w;
  const Eigen::Vector3d c(0.1, 0, 0), u = Eigen::Vector3d(1, 1, 0).normalized();
  ReceptiveField(options_, c, 0.04, u, 0.8, &x, &w);
  ASSERT_EQ(x.cols(), 45);
  double sum = 0;
  for (Eigen::Index s = 0; s < x.cols(); ++s) {
    sum += w[static_cast<size_t>(s)];
    const Eigen::Vector3d q = (x.col(s) - c) / 0.04;  // in units of r
    EXPECT_GE(q.norm(), 0.75 - 1e-12);
    EXPECT_LE(q.norm(), 0.85 + 1e-12);
    EXPECT_GE(q.normalized().dot(u), std::cos(DegToRad(20)) - 1e-12);
  }
  // Integral of t^2 dt dOmega over the band and the cap (Gauss-Legendre 3 is exact for t^2).
  const double omega = kTwoPi * (1 - std::cos(DegToRad(20)));
  EXPECT_NEAR(sum, omega * (std::pow(0.85, 3) - std::pow(0.75, 3)) / 3, 1e-12);
}

TEST_F(RayGpisTest, EveryRayHitsASphereAtTheAnalyticDepth) {
  Configure("num_directions: 256");
  const Eigen::Vector3d centre(0.003, -0.002, 0.001);
  const auto cloud = Sphere(20000, 2.0, centre);
  const RayField f = dut_->Compute(cloud);
  EXPECT_LT((f.c - centre).norm(), 1e-4);
  EXPECT_NEAR(f.r_m, kRadius, 1e-4);
  EXPECT_EQ(f.num_hits, 256);
  EXPECT_EQ(f.num_misses, 0);
  // Point spacing of 20k points on the sphere: sqrt(4 pi R^2 / N), about 1 mm.
  const double spacing = std::sqrt(4 * kPi * kRadius * kRadius / 20000);
  EXPECT_NEAR(f.d1nn_m, spacing, 0.3 * spacing);
  // The first sample within tau_hit of P_t: every point is on the sphere, so no sample before
  // depth R - tau_hit is within tau_hit; the first after it is, to one sample and the spacing.
  const double dt_m = 2.2 / 127 * f.r_m;
  for (size_t i = 0; i < f.u.size(); ++i) {
    EXPECT_EQ(f.kind[i], RayField::kHit);
    const double depth_m = f.t0[i] * f.r_m;
    EXPECT_GE(depth_m, kRadius - 0.005 - 1e-4);  // 1e-4: c is off the centre by that much
    EXPECT_LE(depth_m, kRadius - 0.005 + dt_m + spacing);
  }
}

TEST_F(RayGpisTest, SkippingSamplesGivesTheDepthsOfTestingEverySample) {
  // Brute force over every t_j with the same definition (A.5).
  Configure("num_directions: 128");
  const auto cloud = mesh::SampleSurface(mesh::MakeObject("l_block").mesh, 5000, 3);
  const RayField f = dut_->Compute(cloud);
  const double dt = 2.2 / 127;
  for (size_t i = 0; i < f.u.size(); ++i) {
    double t0 = std::nan("");
    for (int j = 0; j < 128 && std::isnan(t0); ++j) {
      const Eigen::Vector3d x = f.c + j * dt * f.r_m * f.u[i];
      for (const auto& p : cloud) {
        if ((p.cast<double>() - x).norm() < 0.005) {
          t0 = j * dt;
          break;
        }
      }
    }
    if (std::isnan(t0)) {
      EXPECT_NE(f.kind[i], RayField::kHit) << i;
    } else {
      ASSERT_EQ(f.kind[i], RayField::kHit) << i;
      EXPECT_NEAR(f.t0[i], t0, 1e-9) << i;
    }
  }
}

TEST_F(RayGpisTest, MissRaysTakeInterpolatedDepthsOrAreExcluded) {
  Configure("num_directions: 512");
  // The upper half is missing: c moves down, rays towards it miss.
  const RayField f = dut_->Compute(Sphere(20000, 0.0));
  ASSERT_GT(f.num_misses, 0);
  ASSERT_GT(f.num_interpolated, 0);
  std::vector<Eigen::Vector3d> hit_dirs;
  std::vector<double> hit_t0;
  for (size_t i = 0; i < f.u.size(); ++i) {
    if (f.kind[i] == RayField::kHit) {
      hit_dirs.push_back(f.u[i]);
      hit_t0.push_back(f.t0[i]);
    }
  }
  int excluded = 0;
  for (size_t i = 0; i < f.u.size(); ++i) {
    if (f.kind[i] == RayField::kHit) continue;
    double max_cos = -1;
    for (const auto& h : hit_dirs) max_cos = std::max(max_cos, f.u[i].dot(h));
    if (max_cos < 0.6) {
      EXPECT_EQ(f.kind[i], RayField::kExcluded) << i;
      EXPECT_TRUE(std::isnan(f.t0[i]));
      EXPECT_EQ(f.U[i], 0.0);
      ++excluded;
      continue;
    }
    ASSERT_EQ(f.kind[i], RayField::kInterpolated) << i;
    // (A.9): a convex combination of the neighbours' depths.
    std::vector<size_t> H;
    std::vector<double> alpha;
    InterpolationWeights(f.u[i], hit_dirs, 0.6, 0.08, &H, &alpha);
    double t0 = 0;
    for (size_t k = 0; k < H.size(); ++k) t0 += alpha[k] * hit_t0[H[k]];
    EXPECT_NEAR(f.t0[i], t0, 1e-12);
    EXPECT_GT(f.U[i], 0.0);
  }
  EXPECT_GT(excluded, 0);  // the pole is 63 deg from the rim seen from c: beyond acos(0.6)
  EXPECT_EQ(f.num_hits + f.num_interpolated + excluded, 512);

  Configure("num_directions: 512\nmiss_interpolation: false");
  const RayField no_interp = dut_->Compute(Sphere(20000, 0.0));
  EXPECT_EQ(no_interp.num_interpolated, 0);
  for (size_t i = 0; i < f.u.size(); ++i) {
    EXPECT_EQ(no_interp.kind[i] == RayField::kHit, f.kind[i] == RayField::kHit);
  }
}

TEST_F(RayGpisTest, HalfSphereNbvPointsToTheMissingSide) {
  for (const char* ablation : {"", "receptive_field: false", "novelty: false"}) {
    SCOPED_TRACE(ablation);
    Configure(ablation);
    const RayField f = dut_->Compute(Sphere(20000, 0.0));  // the upper half is missing
    ASSERT_GE(f.best, 0);
    const auto best = static_cast<size_t>(f.best);
    EXPECT_GT(f.u[best].z(), 0.5);
    // Observed directions are certain and not novel; unobserved ones are both.
    double observed_max = 0;
    for (size_t i = 0; i < f.u.size(); ++i) {
      if (f.kind[i] == RayField::kHit && f.u[i].z() < -0.3) {
        observed_max = std::max(observed_max, f.Score(i));
      }
    }
    EXPECT_LT(observed_max, 0.1 * f.Score(best));
  }
}

// Issue 14, lead 2: a thin plate, 8 x 6 x 0.6 cm, every face sampled (2 mm grid) with viewing
// directions along the outward normals; `with_bottom` false leaves the bottom (z < 0) unseen.
void Plate(bool with_bottom, std::vector<Eigen::Vector3f>* points,
           std::vector<Eigen::Vector3f>* view_dirs) {
  const double hx = 0.04, hy = 0.03, hz = 0.003, step = 0.002;
  points->clear();
  view_dirs->clear();
  auto add = [&](double x, double y, double z, const Eigen::Vector3d& n) {
    points->push_back(Eigen::Vector3f(x, y, z));
    view_dirs->push_back(n.cast<float>());
  };
  for (double x = -hx; x <= hx + 1e-9; x += step) {
    for (double y = -hy; y <= hy + 1e-9; y += step) {
      add(x, y, hz, Eigen::Vector3d::UnitZ());
      if (with_bottom) add(x, y, -hz, -Eigen::Vector3d::UnitZ());
    }
  }
  for (double z : {-hz, 0.0, hz}) {
    for (double x = -hx; x <= hx + 1e-9; x += step) {
      add(x, hy, z, Eigen::Vector3d::UnitY());
      add(x, -hy, z, -Eigen::Vector3d::UnitY());
    }
    for (double y = -hy; y <= hy + 1e-9; y += step) {
      add(hx, y, z, Eigen::Vector3d::UnitX());
      add(-hx, y, z, -Eigen::Vector3d::UnitX());
    }
  }
}

// The field of the plate with every face seen, under the options in `config_text`.
RayField WholePlateField(const std::string& config_text) {
  config::RayGpisOptions options;
  config::ParseConfigText(config_text, "ray_gpis", &options);
  std::vector<Eigen::Vector3f> points, dirs;
  Plate(true, &points, &dirs);
  return RayGpis(options).Compute(points, dirs);
}

TEST(RayGpisPlateTest, FromTheBoxCentreEveryRayOfAThinPlateHitsAtTheCentre) {
  const RayField f = WholePlateField("num_directions: 256");
  EXPECT_EQ(f.num_hits, 256);
  for (size_t i = 0; i < f.u.size(); ++i)
    EXPECT_EQ(f.t0[i], 0.0) << i;  // c is 3 mm from both faces
}

TEST(RayGpisPlateTest, OutsideInAnchorsAThinPlateOnItsSurface) {
  const RayField f = WholePlateField("num_directions: 256\nray_origin: OUTSIDE_IN");
  ASSERT_EQ(f.num_hits, 256);
  const double dt_m = 2.2 / 127 * f.r_m;
  int checked = 0;
  for (size_t i = 0; i < f.u.size(); ++i) {
    // The plate's tau_hit neighbourhood lies within the box grown by tau_hit on every side:
    // the ray cannot meet it beyond where it leaves that box.
    const Eigen::Vector3d u = f.u[i];
    const double tau = 0.005;
    const double exit_m = std::min({(0.04 + tau) / std::max(1e-9, std::abs(u.x())),
                                    (0.03 + tau) / std::max(1e-9, std::abs(u.y())),
                                    (0.003 + tau) / std::max(1e-9, std::abs(u.z()))});
    const double depth_m = f.t0[i] * f.r_m;
    EXPECT_LE(depth_m, exit_m + 1e-6) << i;
    if (std::abs(u.z()) > 0.9) {
      // Through a face: its 2 mm grid is within 1.5 mm of every point of the face, so a sample
      // less than sqrt(tau^2 - 1.5^2) = 4.7 mm above the face is within tau of a point.
      EXPECT_GE(depth_m, (0.003 + 0.0047) / std::abs(u.z()) - dt_m - 1e-6) << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 10);
}

TEST_F(RayGpisTest, AThinPlateSeenFromAboveNeedsItsBottom) {
  std::vector<Eigen::Vector3f> points, dirs;
  Plate(false, &points, &dirs);
  // The paper's rays: every ray hits at c, U is flat and tiny, u* is arbitrary.
  Configure("num_directions: 512");
  const RayField paper = dut_->Compute(points, dirs);
  EXPECT_EQ(paper.num_hits, 512);
  EXPECT_EQ(paper.num_misses, 0);
  // Outside in, a point counting only for rays from the side it was seen from: the rays from
  // below miss, and u* points down.
  Configure("num_directions: 512\nray_origin: OUTSIDE_IN\nhit_requires_facing: true");
  const RayField f = dut_->Compute(points, dirs);
  EXPECT_GT(f.num_misses, 100);
  for (size_t i = 0; i < f.u.size(); ++i) {
    if (f.u[i].z() > 0.2) {
      EXPECT_EQ(f.kind[i], RayField::kHit) << i;  // the top is seen
    }
    if (f.u[i].z() < -0.3) {
      EXPECT_NE(f.kind[i], RayField::kHit) << i;
    }
  }
  ASSERT_GE(f.best, 0);
  EXPECT_LT(f.u[static_cast<size_t>(f.best)].z(), -0.2);
  // Without viewing directions the facing rule has nothing to test: every point counts.
  const RayField no_dirs = dut_->Compute(points);
  EXPECT_EQ(no_dirs.num_misses, 0);
}

TEST_F(RayGpisTest, OutsideInOnASphereStopsAtTheOuterNeighbourhood) {
  Configure("num_directions: 256\nray_origin: OUTSIDE_IN\nhit_requires_facing: true");
  std::vector<Eigen::Vector3f> dirs;
  const auto cloud = Sphere(20000, 2.0);
  for (const auto& p : cloud) dirs.push_back(p.normalized());
  const RayField f = dut_->Compute(cloud, dirs);
  EXPECT_EQ(f.num_hits, 256);
  const double dt_m = 2.2 / 127 * f.r_m;
  const double spacing = std::sqrt(4 * kPi * kRadius * kRadius / 20000);
  for (size_t i = 0; i < f.u.size(); ++i) {
    const double depth_m = f.t0[i] * f.r_m;
    EXPECT_LE(depth_m, kRadius + 0.005 + 1e-4) << i;
    EXPECT_GE(depth_m, kRadius + 0.005 - dt_m - spacing) << i;
  }
}

TEST_F(RayGpisTest, EmptyOrDegenerateCloudsGiveNoCandidate) {
  Configure("");
  EXPECT_EQ(dut_->Compute({}).best, -1);
  EXPECT_EQ(dut_->Compute(std::vector<Eigen::Vector3f>(10, Eigen::Vector3f(0.1f, 0, 0))).best, -1);
}

// The production solver (LOCAL) against the exact dense GP over many planning steps: partial
// views of the six objects.
TEST_F(RayGpisTest, LocalSolverPicksTheDenseNbvOnAtLeast95PercentOfSteps) {
  const std::string common = "num_directions: 512\n";
  Configure(common + "gp { solver: LOCAL }");
  const RayGpis local(options_);
  Configure(common + "gp { solver: DENSE }");
  const RayGpis dense(options_);
  int steps = 0, same = 0;
  std::string differences;
  for (const std::string& name : mesh::KnownObjectNames()) {
    std::vector<Eigen::Vector3f> normals;
    const auto all = mesh::SampleSurface(mesh::MakeObject(name).mesh, 12000, 5, &normals);
    for (const Eigen::Vector3d& view : FibonacciDirections(5)) {
      std::vector<Eigen::Vector3f> seen;  // the side facing `view`
      for (size_t i = 0; i < all.size(); ++i) {
        if (normals[i].cast<double>().dot(view) > 0.1) seen.push_back(all[i]);
      }
      const RayField a = local.Compute(seen), b = dense.Compute(seen);
      ASSERT_GE(a.best, 0);
      ASSERT_GE(b.best, 0);
      ++steps;
      // The same direction, or one the dense GP scores equally (an exact tie, to 1e-6).
      const auto ia = static_cast<size_t>(a.best), ib = static_cast<size_t>(b.best);
      same += a.best == b.best || b.Score(ia) >= (1 - 1e-6) * b.Score(ib);
      if (a.best != b.best) {
        const double cos_ab =
            a.u[static_cast<size_t>(a.best)].dot(b.u[static_cast<size_t>(b.best)]);
        differences += " " + name + ": " +
                       std::to_string(RadToDeg(std::acos(std::min(1.0, cos_ab)))) + " deg;";
      }
    }
  }
  EXPECT_GE(same, 0.95 * steps) << same << " of " << steps << ", differences:" << differences;
}

}  // namespace
}  // namespace aurora::planner
