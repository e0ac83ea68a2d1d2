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

// The same rule for a Gram matrix G = A A^T (eigenvalues sigma_i^2), with
// eps^2 given:
//   G^# = U diag(1 / max(sigma_i^2, eps^2)) U^T,
// and, with a `floor` > 0 (at most eps^2), eigenvalues below the floor
// weighted 1 / eps^2 x s(sigma^2 / floor), s the smoothstep 3 x^2 - 2 x^3: a
// direction that is round-off (sigma^2 << floor) gets no weight, and the gain
// sigma x weight stays continuous as a direction crosses the floor.
// Fast path: a Cholesky inverse, accepted when 1 / trace(G^-1) >= eps^2 (a lower
// bound of the smallest eigenvalue), so that no direction needs damping;
// otherwise the eigen-decomposition. Returns the number of damped directions
// (P for a G with NaN/inf, then G^# = 0). `smallest_eigenvalue` (telemetry)
// receives a lower bound of G's smallest eigenvalue: 1 / trace(G^-1) on the
// fast path (at most P times too small), the eigenvalue itself otherwise.
template <typename Scalar, int P>
int damped_gram_inverse_with(const Mat<Scalar, P, P>& gram, Scalar eps_squared, Mat<Scalar, P, P>& gram_inv,
                             Scalar& smallest_eigenvalue, Scalar floor = Scalar(0)) {
  if (!all_finite(gram)) {
    gram_inv.setZero();
    smallest_eigenvalue = Scalar(0);
    return P;
  }
  Mat<Scalar, P, P> l;
  if (cholesky_factor<Scalar, P>(gram, l)) {
    inverse_from_cholesky_factor<Scalar, P>(l, gram_inv);
    const Scalar inverse_trace = gram_inv.trace();
    if (inverse_trace > Scalar(0) && Scalar(1) >= eps_squared * inverse_trace) {
      smallest_eigenvalue = Scalar(1) / inverse_trace;
      return 0;
    }
  }
  Eigen::SelfAdjointEigenSolver<Mat<Scalar, P, P>> eig(gram);
  const Vec<Scalar, P>& sigma_squared = eig.eigenvalues();  // ascending
  Vec<Scalar, P> weight;
  int damped = 0;
  for (int i = 0; i < P; ++i) {
    if (sigma_squared(i) >= eps_squared) {
      weight(i) = Scalar(1) / sigma_squared(i);
    } else {
      weight(i) = Scalar(1) / eps_squared;
      if (sigma_squared(i) < floor) {
        const Scalar x = sigma_squared(i) > Scalar(0) ? sigma_squared(i) / floor : Scalar(0);
        weight(i) *= x * x * (Scalar(3) - Scalar(2) * x);
      }
      ++damped;
    }
  }
  gram_inv.noalias() = eig.eigenvectors() * weight.asDiagonal() * eig.eigenvectors().transpose();
  smallest_eigenvalue = sigma_squared(0) > Scalar(0) ? sigma_squared(0) : Scalar(0);
  return damped;
}

// eps from the settings: eps^2 = max(relative_threshold^2 trace(G), absolute_threshold^2),
// trace(G) = |A|_F^2. A zero (or NaN) G has G^# = 0. `conditioning` (telemetry,
// if asked for): the smallest eigenvalue's bound above over trace(G), i.e.
// sigma_min^2 / |A|_F^2 (on the fast path 1 / (trace(G^-1) trace(G)), at most
// P times smaller), in [0, 1/P]: the inverse is damped below
// relative_threshold^2 (1e-6), 0 at rank loss or for a zero or NaN G. The
// same figure as damped_task_inertia's while its floor does not act.
template <typename Scalar, int P>
int damped_gram_inverse(const Mat<Scalar, P, P>& gram, Mat<Scalar, P, P>& gram_inv,
                        const PseudoInverseSettings<Scalar>& settings = PseudoInverseSettings<Scalar>(),
                        Scalar* conditioning = nullptr) {
  const Scalar trace = gram.trace();
  if (!all_finite(gram) || !(trace > Scalar(0))) {  // NaN/inf, or A = 0
    gram_inv.setZero();
    if (conditioning != nullptr) *conditioning = Scalar(0);
    return P;
  }
  const Scalar eps_relative_squared = settings.relative_threshold * settings.relative_threshold * trace;
  const Scalar eps_absolute_squared = settings.absolute_threshold * settings.absolute_threshold;
  const Scalar eps_squared = eps_relative_squared > eps_absolute_squared ? eps_relative_squared : eps_absolute_squared;
  Scalar smallest;
  const int damped = damped_gram_inverse_with<Scalar, P>(gram, eps_squared, gram_inv, smallest);
  if (conditioning != nullptr) *conditioning = smallest / trace;
  return damped;
}

// The task inertia of OSFTDE eq. (12), Lambda_i = (J_i A^-1 J_i^T)^-1, damped
// at and near rank loss by the rule above: J_i A^-1 J_i^T is the Gram matrix
// of J_i A^-1/2, so along a direction whose eigenvalue sigma^2 falls below
// eps^2 the task inertia stays at 1/eps^2 and the torque J_i^T Lambda_i a_i
// falls continuously to zero at the singular posture (as sigma / eps^2), with
// no jump where the damping starts. eps^2 = max(threshold^2 trace(G),
// sqrt(machine eps) reference_scale): relative to the matrix's own size (the
// damping starts where sigma_min falls below 1e-3 of |J_i A^-1/2|_F, as in
// damped_pseudo_inverse), and not below sqrt(machine eps) x the size the
// matrix would have without rank loss (|J_i|^2 |A^-1|). Below that floor a
// direction is round-off left by the projection (the higher tasks have used
// it up), not a posture: its weight tapers to zero (the rule's floor above),
// so a task with no freedom left gets no task inertia rather than 1/round-off
// or 1/eps^2, which would leak round-off into the other tasks.
// `conditioning` (telemetry, dimensionless): threshold^2 x (a lower bound of)
// the smallest eigenvalue over eps^2, i.e. sigma_min^2 / trace(G) while the
// floor does not act; the inverse is damped below threshold^2 (1e-6), 0 at
// rank loss.
template <typename Scalar, int M>
int damped_task_inertia(const Mat<Scalar, M, M>& lambda_inverse, Scalar reference_scale, Mat<Scalar, M, M>& lambda,
                        Scalar& conditioning,
                        Scalar threshold = PseudoInverseSettings<Scalar>().relative_threshold) {
  const Scalar threshold_squared = threshold * threshold;
  const Scalar relative = threshold_squared * lambda_inverse.trace();
  const Scalar floor = default_rank_threshold<Scalar>() * reference_scale;
  const Scalar eps_squared = relative > floor ? relative : floor;
  if (!(eps_squared > Scalar(0))) {  // J_i = 0 (a task with no effect on the joints), or NaN
    lambda.setZero();
    conditioning = Scalar(0);
    return M;
  }
  Scalar smallest;
  const int damped = damped_gram_inverse_with<Scalar, M>(lambda_inverse, eps_squared, lambda, smallest, floor);
  conditioning = threshold_squared * smallest / eps_squared;
  return damped;
}

// Damped Moore-Penrose pseudo-inverse of a fixed-size matrix by the rule
// above: A^+ = A^T (A A^T)^# for a wide A (A^T A for a tall one), which is the
// rule because A^T u_i = sigma_i v_i. The tests compare it with an SVD.
// `conditioning` as damped_gram_inverse's, of that Gram matrix.
template <typename Scalar, int R, int C>
int damped_pseudo_inverse(const Mat<Scalar, R, C>& a, Mat<Scalar, C, R>& a_pinv,
                          const PseudoInverseSettings<Scalar>& settings = PseudoInverseSettings<Scalar>(),
                          Scalar* conditioning = nullptr) {
  constexpr int P = R < C ? R : C;
  if (!all_finite(a)) {  // NaN/inf: a zero result (not A^T 0, which would carry the NaN)
    a_pinv.setZero();
    if (conditioning != nullptr) *conditioning = Scalar(0);
    return P;
  }
  Mat<Scalar, P, P> gram, gram_inv;
  if constexpr (R <= C) {
    gram.noalias() = a * a.transpose();
  } else {
    gram.noalias() = a.transpose() * a;
  }
  const int damped = damped_gram_inverse<Scalar, P>(gram, gram_inv, settings, conditioning);
  if constexpr (R <= C) {
    a_pinv.noalias() = a.transpose() * gram_inv;
  } else {
    a_pinv.noalias() = gram_inv * a.transpose();
  }
  return damped;
}

}  // namespace osftde
