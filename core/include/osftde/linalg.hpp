// Small fixed-size linear algebra that stays defined at singular inputs.
#pragma once

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "osftde/types.hpp"

namespace osftde {

// sqrt(machine epsilon): 1.5e-8 for double, 3.5e-4 for float.
template <typename Scalar>
inline Scalar default_rank_threshold() {
  using std::sqrt;
  return sqrt(Eigen::NumTraits<Scalar>::epsilon());
}

// Inverse of a symmetric positive semi-definite matrix that is robust to rank
// loss. `reference_scale` is the size the matrix would have without rank loss
// (for a task inertia's inverse: |J|^2 |A^-1|); a direction whose eigenvalue is
// below `relative_threshold * reference_scale` counts as lost. The fast path is
// a Cholesky factorisation, accepted when every pivot clears that bound and the
// pivots' ratio is not extreme. Otherwise (a
// task at or near a singular posture, or a task with no remaining null space)
// the eigen-decomposition is used and eigenvalues below the threshold are
// dropped, which yields the Moore-Penrose pseudo-inverse of the well-conditioned
// part: the task force along a lost direction is zero instead of unbounded.
// Returns the number of directions that were dropped.
template <typename Scalar, int M>
int spd_inverse_or_pseudo_inverse(const Mat<Scalar, M, M>& a, Mat<Scalar, M, M>& a_inv, Scalar reference_scale,
                                  Scalar relative_threshold = default_rank_threshold<Scalar>()) {
  const Scalar cutoff = relative_threshold * reference_scale;
  const Scalar scale = a.diagonal().cwiseAbs().maxCoeff();
  if (!(scale > cutoff)) {  // also catches NaN
    a_inv.setZero();
    return M;
  }
  Eigen::LLT<Mat<Scalar, M, M>> llt(a);
  if (llt.info() == Eigen::Success) {
    const auto d = llt.matrixLLT().diagonal();
    const Scalar min_pivot = d.minCoeff();
    const Scalar max_pivot = d.maxCoeff();
    // Pivots are square roots of the Schur complements.
    if (min_pivot * min_pivot > cutoff && min_pivot * min_pivot > relative_threshold * max_pivot * max_pivot) {
      a_inv.setIdentity();
      llt.solveInPlace(a_inv);
      return 0;
    }
  }
  Eigen::SelfAdjointEigenSolver<Mat<Scalar, M, M>> eig(a);
  const auto& lambda = eig.eigenvalues();
  Vec<Scalar, M> inv_lambda;
  int dropped = 0;
  for (int i = 0; i < M; ++i) {
    if (lambda(i) > cutoff) {
      inv_lambda(i) = Scalar(1) / lambda(i);
    } else {
      inv_lambda(i) = Scalar(0);
      ++dropped;
    }
  }
  a_inv = eig.eigenvectors() * inv_lambda.asDiagonal() * eig.eigenvectors().transpose();
  return dropped;
}

}  // namespace osftde
