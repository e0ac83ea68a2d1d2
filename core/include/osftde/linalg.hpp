// Small fixed-size linear algebra that stays defined at singular inputs.
#pragma once

#include <cmath>
#include <limits>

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

// Cholesky factor of a symmetric A = L L^T (only A's lower triangle is read;
// L lower triangular, zeros above). Returns false as soon as a pivot is not
// positive: A is not positive definite, or holds NaN. Fixed-size loops, like
// the inverse below: Eigen::LLT also computes A's L1 norm (for rcond()) and
// runs its general unblocked kernel, twice the instructions at m = 3.
template <typename Scalar, int M>
bool cholesky_factor(const Mat<Scalar, M, M>& a, Mat<Scalar, M, M>& l) {
  using std::sqrt;
  for (int j = 0; j < M; ++j) {
    Scalar pivot = a(j, j);
    for (int k = 0; k < j; ++k) pivot -= l(j, k) * l(j, k);
    if (!(pivot > Scalar(0))) return false;
    const Scalar ljj = sqrt(pivot);
    const Scalar inv_ljj = Scalar(1) / ljj;
    l(j, j) = ljj;
    for (int i = j + 1; i < M; ++i) {
      Scalar s = a(i, j);
      for (int k = 0; k < j; ++k) s -= l(i, k) * l(j, k);
      l(i, j) = s * inv_ljj;
    }
    for (int i = 0; i < j; ++i) l(i, j) = Scalar(0);
  }
  return true;
}

// Inverse of a symmetric positive definite A = L L^T from its Cholesky factor
// (L in the lower triangle of `factor`, as cholesky_factor leaves it):
// A^-1 = L^-T L^-1, with L^-1 by forward substitution. Fixed-size loops that
// the compiler unrolls; Eigen's llt.solveInPlace(Identity) runs its blocked
// triangular solver instead, several times the instructions at these sizes
// (bench_cycle's callgrind mode). The result is exactly symmetric.
template <typename Scalar, int M>
void inverse_from_cholesky_factor(const Mat<Scalar, M, M>& factor, Mat<Scalar, M, M>& a_inv) {
  Mat<Scalar, M, M> w;  // W = L^-1, lower triangular; column j solves L w_j = e_j
  for (int j = 0; j < M; ++j) {
    w(j, j) = Scalar(1) / factor(j, j);
    for (int i = j + 1; i < M; ++i) {
      Scalar s = Scalar(0);
      for (int k = j; k < i; ++k) s += factor(i, k) * w(k, j);
      w(i, j) = -s / factor(i, i);
    }
  }
  // A^-1 = W^T W: (A^-1)_ij = sum_{k >= max(i, j)} w_ki w_kj.
  for (int j = 0; j < M; ++j) {
    for (int i = j; i < M; ++i) {
      Scalar s = Scalar(0);
      for (int k = i; k < M; ++k) s += w(k, i) * w(k, j);
      a_inv(i, j) = s;
      a_inv(j, i) = s;
    }
  }
}

// Inverse of a matrix that must be symmetric positive definite (an inertia).
// Returns false, and fills a_inv with NaN so that a torque computed from it is
// caught by SafetyGuard as non-finite (latched zero torque), when the Cholesky
// factorisation fails: a model whose inertia is not positive definite.
template <typename Scalar, int M>
bool spd_inverse(const Mat<Scalar, M, M>& a, Mat<Scalar, M, M>& a_inv) {
  Mat<Scalar, M, M> l;
  if (!cholesky_factor<Scalar, M>(a, l) || !all_finite(l.diagonal())) {
    a_inv.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return false;
  }
  inverse_from_cholesky_factor<Scalar, M>(l, a_inv);
  return true;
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
  Mat<Scalar, M, M> l;
  if (cholesky_factor<Scalar, M>(a, l)) {
    const auto d = l.diagonal();
    const Scalar min_pivot = d.minCoeff();
    const Scalar max_pivot = d.maxCoeff();
    // Pivots are square roots of the Schur complements.
    if (min_pivot * min_pivot > cutoff && min_pivot * min_pivot > relative_threshold * max_pivot * max_pivot) {
      inverse_from_cholesky_factor<Scalar, M>(l, a_inv);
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

// Damped inverses that stay defined, and continuous, at and near rank loss.
// For a matrix A with singular values sigma_i and the cut-off
// eps = max(relative_threshold * |A|_F, absolute_threshold), each singular
// value is inverted as
//   1 / sigma            for sigma >= eps   (exact pseudo-inverse there)
//   sigma / eps^2        for sigma <  eps   (damped least squares with the
//                         damping lambda^2 = eps^2 - sigma^2, the numerical
//                         filtering of Maciejewski and Klein 1988)
// so the gain along a direction that approaches a singularity rises to 1/eps
// and falls back to zero at the singularity itself, continuously on both
// sides: no jump in torque when a posture crosses the threshold.
template <typename Scalar>
struct PseudoInverseSettings {
  Scalar relative_threshold = Scalar(1e-3);  // eps relative to |A|_F (sigma_max <= |A|_F <= sqrt(rank) sigma_max)
  Scalar absolute_threshold = Scalar(0);     // floor of eps (units of A)
};

// The same rule for a Gram matrix G = A A^T (eigenvalues sigma_i^2):
//   G^# = U diag(1 / max(sigma_i^2, eps^2)) U^T,  eps^2 from trace(G) = |A|_F^2.
// Fast path: a Cholesky inverse, accepted when 1 / trace(G^-1) >= eps^2 (a lower
// bound of the smallest eigenvalue), so that no direction needs damping;
// otherwise the eigen-decomposition. Returns the number of damped directions.
template <typename Scalar, int P>
int damped_gram_inverse(const Mat<Scalar, P, P>& gram, Mat<Scalar, P, P>& gram_inv,
                        const PseudoInverseSettings<Scalar>& settings = PseudoInverseSettings<Scalar>()) {
  const Scalar trace = gram.trace();
  if (!all_finite(gram) || !(trace > Scalar(0))) {  // NaN/inf, or A = 0
    gram_inv.setZero();
    return P;
  }
  const Scalar eps_relative_squared = settings.relative_threshold * settings.relative_threshold * trace;
  const Scalar eps_absolute_squared = settings.absolute_threshold * settings.absolute_threshold;
  const Scalar eps_squared = eps_relative_squared > eps_absolute_squared ? eps_relative_squared : eps_absolute_squared;
  Mat<Scalar, P, P> l;
  if (cholesky_factor<Scalar, P>(gram, l)) {
    inverse_from_cholesky_factor<Scalar, P>(l, gram_inv);
    const Scalar inverse_trace = gram_inv.trace();
    if (inverse_trace > Scalar(0) && Scalar(1) >= eps_squared * inverse_trace) return 0;
  }
  Eigen::SelfAdjointEigenSolver<Mat<Scalar, P, P>> eig(gram);
  const Vec<Scalar, P>& sigma_squared = eig.eigenvalues();
  Vec<Scalar, P> weight;
  int damped = 0;
  for (int i = 0; i < P; ++i) {
    if (sigma_squared(i) >= eps_squared) {
      weight(i) = Scalar(1) / sigma_squared(i);
    } else {
      weight(i) = Scalar(1) / eps_squared;
      ++damped;
    }
  }
  gram_inv.noalias() = eig.eigenvectors() * weight.asDiagonal() * eig.eigenvectors().transpose();
  return damped;
}

// Damped Moore-Penrose pseudo-inverse of a fixed-size matrix by the rule
// above: A^+ = A^T (A A^T)^# for a wide A (A^T A for a tall one), which is the
// rule because A^T u_i = sigma_i v_i. The tests compare it with an SVD.
template <typename Scalar, int R, int C>
int damped_pseudo_inverse(const Mat<Scalar, R, C>& a, Mat<Scalar, C, R>& a_pinv,
                          const PseudoInverseSettings<Scalar>& settings = PseudoInverseSettings<Scalar>()) {
  constexpr int P = R < C ? R : C;
  if (!all_finite(a)) {  // NaN/inf: a zero result (not A^T 0, which would carry the NaN)
    a_pinv.setZero();
    return P;
  }
  Mat<Scalar, P, P> gram, gram_inv;
  if constexpr (R <= C) {
    gram.noalias() = a * a.transpose();
  } else {
    gram.noalias() = a.transpose() * a;
  }
  const int damped = damped_gram_inverse<Scalar, P>(gram, gram_inv, settings);
  if constexpr (R <= C) {
    a_pinv.noalias() = a.transpose() * gram_inv;
  } else {
    a_pinv.noalias() = gram_inv * a.transpose();
  }
  return damped;
}

}  // namespace osftde
