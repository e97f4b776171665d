#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <vector>

#include "common/geometry/point_index.h"
#include "services/planner/proto/planner_options.pb.h"

namespace aurora::planner {

using geometry::PointIndex;

// The covariance k(x, x') of the implicit-surface GP (paper, Appendix B, equation A.11),
// normalised to unit prior variance k(x, x) = 1 so that the variance is scale-free.
class GpKernel {
 public:
  // `r_m`: the bounding radius r of P_t (the squared-exponential length scale is in units of
  // it); `thin_plate_R_m`: R of the thin-plate kernel, at least the largest distance between
  // any two points the GP will see (training or query), where k falls to 0.
  GpKernel(const config::GpOptions& options, double r_m, double thin_plate_R_m);

  // k as a function of the squared distance |x - x'|^2.
  double operator()(double squared_distance_m2) const {
    if (thin_plate_) {
      // Williams & Fitzgibbon: (2 d^3 - 3 R d^2 + R^3) / R^3 = 1 + s^2 (2 s - 3), s = d / R;
      // (R - d)^2 (2 d + R) stays >= 0 and reaches 0 with zero slope at d = R.
      const double s = std::sqrt(squared_distance_m2) * inv_R_;
      return s >= 1 ? 0.0 : 1.0 + s * s * (2.0 * s - 3.0);
    }
    return std::exp(-squared_distance_m2 * inv_two_l2_);
  }

 private:
  bool thin_plate_;
  double inv_R_ = 0;
  double inv_two_l2_ = 0;
};

// The posterior variance of a GP fitted on training locations X (the hit anchors):
//   sigma^2(x) = k(x, x) - k_x^T (K + sigma_n^2 I)^-1 k_x          (Appendix B, equation A.14).
// The variance depends on the training locations only, so there are no labels y and no
// prior mean here; the GP's mean (A.13) is not needed by the planner.
//
// Two solvers (GpOptions.solver):
// - DENSE: one Cholesky factor of K + sigma_n^2 I on every anchor; exact.
// - LOCAL: for each receptive field, a GP on the `local_anchors` anchors nearest the field's
//   centre. Conditioning on a subset can only raise the variance, and anchors beyond the
//   nearest few are screened by them, so the error is one-sided and small near the data;
//   with local_anchors >= |X| it is the dense solver.
// Not thread-safe (scratch space is reused between calls).
class ImplicitSurfaceGp {
 public:
  explicit ImplicitSurfaceGp(const config::GpOptions& options);

  // Fits on `X` (copied). The kernel must be valid for every point queried afterwards.
  void Fit(const std::vector<Eigen::Vector3d>& X, const GpKernel& kernel);

  // sigma^2 at every column of `Q` into `variance`. `centre` picks the local training set
  // (LOCAL): the `local_anchors` nearest it, or `num_anchors` when that is > 0; DENSE
  // ignores both. Without training points the variance is the prior, 1.
  void Variances(const Eigen::Vector3d& centre, const Eigen::Matrix3Xd& Q,
                 Eigen::VectorXd* variance, int num_anchors = 0) const;

  size_t num_training() const { return X_.size(); }
  double noise_variance() const { return options_.noise_variance(); }

 private:
  bool UsesDense() const;
  // Cholesky factor of K(S, S) + sigma_n^2 I for the training points `S` (indices), into
  // `llt`; adds jitter if the factorisation fails.
  void Factor(const std::vector<uint32_t>& S, Eigen::LLT<Eigen::MatrixXd>* llt) const;
  // sigma^2 at Q given the factor over S.
  void Solve(const std::vector<uint32_t>& S, const Eigen::LLT<Eigen::MatrixXd>& llt,
             const Eigen::Matrix3Xd& Q, Eigen::VectorXd* variance) const;

  const config::GpOptions options_;
  std::unique_ptr<GpKernel> kernel_;
  std::vector<Eigen::Vector3d> X_;
  std::vector<Eigen::Vector3f> X_f_;  // for the KD-tree
  std::unique_ptr<PointIndex> index_;
  std::vector<uint32_t> all_;
  mutable Eigen::LLT<Eigen::MatrixXd> dense_llt_;  // LOCAL: factored when first asked for

  // Scratch space of the local solver.
  mutable std::vector<uint32_t> local_;
  mutable std::vector<float> local_d2_;
  mutable Eigen::LLT<Eigen::MatrixXd> local_llt_;
  mutable Eigen::MatrixXd K_, KxQ_;
};

}  // namespace aurora::planner
