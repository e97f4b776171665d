#include "services/planner/core/gp.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "common/config/config_loader.h"

namespace aurora::planner {
namespace {

// The reference: a plain Eigen LLT of K + sigma_n^2 I on every training point.
Eigen::VectorXd ReferenceVariance(const GpKernel& k, double noise,
                                  const std::vector<Eigen::Vector3d>& X,
                                  const Eigen::Matrix3Xd& Q) {
  const auto n = static_cast<Eigen::Index>(X.size());
  Eigen::MatrixXd K(n, n), Kq(n, Q.cols());
  for (Eigen::Index a = 0; a < n; ++a) {
    for (Eigen::Index b = 0; b < n; ++b) {
      K(a, b) = k((X[static_cast<size_t>(a)] - X[static_cast<size_t>(b)]).squaredNorm());
    }
    for (Eigen::Index q = 0; q < Q.cols(); ++q) {
      Kq(a, q) = k((X[static_cast<size_t>(a)] - Q.col(q)).squaredNorm());
    }
  }
  K.diagonal().array() += noise;
  const Eigen::LLT<Eigen::MatrixXd> llt(K);
  Eigen::VectorXd var(Q.cols());
  for (Eigen::Index q = 0; q < Q.cols(); ++q) {
    var[q] = k(0.0) - Kq.col(q).dot(llt.solve(Kq.col(q)));
  }
  return var;
}

// Points on a 4 cm sphere, the shape anchors have.
std::vector<Eigen::Vector3d> SpherePoints(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::vector<Eigen::Vector3d> X;
  for (int i = 0; i < n; ++i)
    X.push_back(0.04 * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
  return X;
}

class GpTest : public ::testing::Test {
 protected:
  void Configure(const std::string& text) {
    options_ = config::GpOptions();
    config::ParseConfigText(text, "gp", &options_);
    dut_ = std::make_unique<ImplicitSurfaceGp>(options_);
  }
  Eigen::VectorXd Variance(const Eigen::Matrix3Xd& Q, const Eigen::Vector3d& centre = {0, 0, 0}) {
    Eigen::VectorXd v;
    dut_->Variances(centre, Q, &v);
    return v;
  }
  config::GpOptions options_;
  std::unique_ptr<ImplicitSurfaceGp> dut_;
};

TEST_F(GpTest, ThinPlateKernelClosedForm) {
  Configure("kernel: THIN_PLATE");
  const GpKernel k(options_, 0.04, 0.2);
  EXPECT_DOUBLE_EQ(k(0), 1.0);
  EXPECT_NEAR(k(0.1 * 0.1), 0.5, 1e-12);  // s = 1/2: 1 + 1/4 (1 - 3)
  EXPECT_NEAR(k(0.2 * 0.2), 0.0, 1e-12);
  EXPECT_EQ(k(0.3 * 0.3), 0.0);  // beyond R: zero, not the cubic's regrowth
  const GpKernel se(
      [] {
        config::GpOptions o;
        o.set_kernel(config::GpOptions::SQUARED_EXPONENTIAL);
        o.set_length_scale(0.5);
        return o;
      }(),
      0.04, 0);
  EXPECT_NEAR(se(0.02 * 0.02), std::exp(-0.5), 1e-12);  // d = l
}

TEST_F(GpTest, VarianceAtATrainingPointIsNoiseLimited) {
  for (const char* kernel : {"THIN_PLATE", "SQUARED_EXPONENTIAL"}) {
    SCOPED_TRACE(kernel);
    Configure(std::string("kernel: ") + kernel + "\nnoise_variance: 0.001\nsolver: DENSE");
    const double noise = 0.001;
    // One point: sigma^2 = 1 - 1 / (1 + sigma_n^2) exactly.
    const std::vector<Eigen::Vector3d> one = {{0.01, 0, 0}};
    dut_->Fit(one, GpKernel(options_, 0.04, 0.2));
    EXPECT_NEAR(Variance(Eigen::Vector3d(0.01, 0, 0))[0], noise / (1 + noise), 1e-12);
    // Many: more data can only lower it.
    const auto X = SpherePoints(200, 1);
    dut_->Fit(X, GpKernel(options_, 0.04, 0.2));
    Eigen::Matrix3Xd Q(3, 20);
    for (int i = 0; i < 20; ++i) Q.col(i) = X[static_cast<size_t>(i)];
    const Eigen::VectorXd v = Variance(Q);
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      EXPECT_GE(v[i], 0.0);
      EXPECT_LE(v[i], noise / (1 + noise) + 1e-12);
    }
  }
}

TEST_F(GpTest, FarAwayTheVarianceReturnsToThePrior) {
  const auto X = SpherePoints(100, 2);
  // Thin plate: beyond R from every anchor k = 0, so sigma^2 = k(x, x) = 1.
  Configure("kernel: THIN_PLATE\nsolver: DENSE");
  dut_->Fit(X, GpKernel(options_, 0.04, 0.1));
  EXPECT_NEAR(Variance(Eigen::Vector3d(0.5, 0, 0))[0], 1.0, 1e-12);
  // And it grows with the distance from the anchors in between.
  const Eigen::VectorXd ramp =
      Variance((Eigen::Matrix3Xd(3, 3) << 0.045, 0.06, 0.09, 0, 0, 0, 0, 0, 0).finished());
  EXPECT_LT(ramp[0], ramp[1]);
  EXPECT_LT(ramp[1], ramp[2]);
  Configure("kernel: SQUARED_EXPONENTIAL\nlength_scale: 0.2\nsolver: DENSE");
  dut_->Fit(X, GpKernel(options_, 0.04, 0));
  EXPECT_NEAR(Variance(Eigen::Vector3d(0.5, 0, 0))[0], 1.0, 1e-9);
  // Without anchors: the prior everywhere.
  dut_->Fit({}, GpKernel(options_, 0.04, 0));
  EXPECT_EQ(Variance(Eigen::Vector3d(0, 0, 0))[0], 1.0);
}

TEST_F(GpTest, DenseSolverMatchesThePlainReference) {
  const auto X = SpherePoints(300, 3);
  Eigen::Matrix3Xd Q = 0.05 * Eigen::Matrix3Xd::Random(3, 50);
  for (const char* kernel : {"THIN_PLATE", "SQUARED_EXPONENTIAL"}) {
    SCOPED_TRACE(kernel);
    Configure(std::string("kernel: ") + kernel + "\nsolver: DENSE\nnoise_variance: 0.001");
    const GpKernel k(options_, 0.04, 0.2);
    dut_->Fit(X, k);
    const Eigen::VectorXd v = Variance(Q);
    const Eigen::VectorXd ref = ReferenceVariance(k, 0.001, X, Q);
    for (Eigen::Index i = 0; i < v.size(); ++i) EXPECT_NEAR(v[i], ref[i], 1e-6 * ref[i] + 1e-12);
  }
}

TEST_F(GpTest, LocalSolverIsExactWithEveryAnchorAndOneSidedWithFewer) {
  const auto X = SpherePoints(400, 4);
  const Eigen::Vector3d centre = X[7];
  Eigen::Matrix3Xd Q(3, 8);
  for (int i = 0; i < 8; ++i) Q.col(i) = centre + 0.003 * Eigen::Vector3d::Random();
  Configure("solver: DENSE");
  const GpKernel k(options_, 0.04, 0.2);
  dut_->Fit(X, k);
  const Eigen::VectorXd dense = Variance(Q);

  Configure("solver: LOCAL\nlocal_anchors: 400");
  dut_->Fit(X, k);
  const Eigen::VectorXd all = Variance(Q, centre);
  Configure("solver: LOCAL\nlocal_anchors: 48");
  dut_->Fit(X, k);
  const Eigen::VectorXd local = Variance(Q, centre);
  for (Eigen::Index i = 0; i < Q.cols(); ++i) {
    EXPECT_NEAR(all[i], dense[i], 1e-6 * dense[i]);
    // Conditioning on fewer anchors cannot lower the variance, and near the centre the
    // nearest anchors screen the others: the excess is a small fraction of the prior.
    EXPECT_GE(local[i], dense[i] * (1 - 1e-6));
    EXPECT_LT(local[i] - dense[i], 5e-3);
  }
}

}  // namespace
}  // namespace aurora::planner
