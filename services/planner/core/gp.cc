#include "services/planner/core/gp.h"

#include <algorithm>
#include <numeric>

namespace aurora::planner {

GpKernel::GpKernel(const config::GpOptions& options, double r_m, double thin_plate_R_m)
    : thin_plate_(options.kernel() != config::GpOptions::SQUARED_EXPONENTIAL) {
  if (thin_plate_) {
    inv_R_ = thin_plate_R_m > 0 ? 1.0 / thin_plate_R_m : 0.0;
  } else {
    const double l = options.length_scale() * r_m;
    inv_two_l2_ = l > 0 ? 1.0 / (2.0 * l * l) : 0.0;
  }
}

ImplicitSurfaceGp::ImplicitSurfaceGp(const config::GpOptions& options) : options_(options) {}

void ImplicitSurfaceGp::Fit(const std::vector<Eigen::Vector3d>& X, const GpKernel& kernel) {
  kernel_ = std::make_unique<GpKernel>(kernel);
  X_ = X;
  X_f_.resize(X.size());
  for (size_t i = 0; i < X.size(); ++i) X_f_[i] = X[i].cast<float>();
  all_.resize(X.size());
  std::iota(all_.begin(), all_.end(), 0u);
  index_.reset();
  dense_llt_ = Eigen::LLT<Eigen::MatrixXd>();
  if (UsesDense()) {
    Factor(all_, &dense_llt_);
  } else {
    index_ = std::make_unique<PointIndex>(&X_f_);
  }
}

bool ImplicitSurfaceGp::UsesDense() const {
  return options_.solver() == config::GpOptions::DENSE ||
         X_.size() <= static_cast<size_t>(options_.local_anchors());
}

void ImplicitSurfaceGp::Factor(const std::vector<uint32_t>& S,
                               Eigen::LLT<Eigen::MatrixXd>* llt) const {
  const auto n = static_cast<Eigen::Index>(S.size());
  K_.resize(n, n);
  for (Eigen::Index a = 0; a < n; ++a) {
    K_(a, a) = 1.0;
    for (Eigen::Index b = a + 1; b < n; ++b) {
      K_(b, a) =
          (*kernel_)((X_[S[static_cast<size_t>(a)]] - X_[S[static_cast<size_t>(b)]]).squaredNorm());
    }
  }
  // K + sigma_n^2 I; in floating point a thin-plate K on close points can lose definiteness,
  // so jitter grows until the factor exists (it always does once the diagonal dominates).
  double noise = options_.noise_variance();
  for (int attempt = 0; attempt < 8; ++attempt, noise *= 10) {
    Eigen::MatrixXd A = K_;
    A.diagonal().array() += noise;
    llt->compute(A.selfadjointView<Eigen::Lower>());
    if (llt->info() == Eigen::Success) return;
  }
  llt->compute(Eigen::MatrixXd::Identity(n, n) * (1.0 + noise));
}

void ImplicitSurfaceGp::Solve(const std::vector<uint32_t>& S,
                              const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::Matrix3Xd& Q,
                              Eigen::VectorXd* variance) const {
  const auto n = static_cast<Eigen::Index>(S.size());
  KxQ_.resize(n, Q.cols());
  for (Eigen::Index q = 0; q < Q.cols(); ++q) {
    for (Eigen::Index a = 0; a < n; ++a) {
      KxQ_(a, q) = (*kernel_)((X_[S[static_cast<size_t>(a)]] - Q.col(q)).squaredNorm());
    }
  }
  // k_x^T (K + sigma_n^2 I)^-1 k_x = |L^-1 k_x|^2                                   (A.14)
  llt.matrixL().solveInPlace(KxQ_);
  *variance = (1.0 - KxQ_.colwise().squaredNorm().array()).max(0.0).matrix().transpose();
}

void ImplicitSurfaceGp::Variances(const Eigen::Vector3d& centre, const Eigen::Matrix3Xd& Q,
                                  Eigen::VectorXd* variance, int num_anchors) const {
  if (X_.empty() || kernel_ == nullptr) {
    variance->setOnes(Q.cols());
    return;
  }
  const int m = num_anchors > 0 ? num_anchors : options_.local_anchors();
  if (UsesDense() || static_cast<size_t>(m) >= X_.size()) {
    if (dense_llt_.rows() != static_cast<Eigen::Index>(X_.size())) {
      Factor(all_, &dense_llt_);  // a local GP asked for every anchor: factor them once
    }
    Solve(all_, dense_llt_, Q, variance);
    return;
  }
  index_->KNearest(centre.cast<float>(), static_cast<size_t>(m), &local_, &local_d2_);
  Factor(local_, &local_llt_);
  Solve(local_, local_llt_, Q, variance);
}

}  // namespace aurora::planner
