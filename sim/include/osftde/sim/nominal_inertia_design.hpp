// Offline choice and check of the constant nominal inertia A_bar of OSFTDE.
//
// Time-delay estimation is stable when the one-period error map
// E(q) = I - A(q)^-1 A_bar contracts: the acceleration error of one period is
// multiplied by E in the next. Two measures of E are reported:
//  - norm2: ||E||_2, the condition ||I - A^-1 A_bar|| < 1 as the TDC literature
//    states it. It is sufficient, but conservative: A^-1 A_bar is not symmetric,
//    and ||E||_2 can exceed 1 while every eigenvalue of E is small.
//  - energy: ||E|| in the kinetic-energy metric of A(q),
//    ||A^1/2 E A^-1/2||_2 = max_k |1 - lambda_k|, lambda_k the generalised
//    eigenvalues of A_bar v = lambda A(q) v; it equals E's spectral radius, so
//    < 1 is also necessary for the frozen posture.
// For a candidate shape A_0 and scale s, A_bar = s A_0, and the worst case over
// a grid of postures f(s) = max_q ||I - s A(q)^-1 A_0|| is convex in s (a
// maximum of norms of affine functions of s): the admissible scales form one
// interval, found by bisection either side of the minimiser. This runs on the
// host before the firmware is built; none of it is on the control path, and
// none of it goes onto a microcontroller (hence its place in sim/, host-only).
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "osftde/types.hpp"

namespace osftde {

enum class TdeNorm { norm2, energy };

// ||I - A^-1 A_bar|| in the kinetic-energy metric of A: max_k |1 - lambda_k|
// over the generalised eigenvalues of (A_bar, A).
template <typename Scalar, int N>
Scalar tde_energy_norm(const Mat<Scalar, N, N>& inertia, const Mat<Scalar, N, N>& nominal_inertia) {
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat<Scalar, N, N>> ges(nominal_inertia, inertia, Eigen::EigenvaluesOnly);
  const Vec<Scalar, N> lambda = ges.eigenvalues();
  return (Vec<Scalar, N>::Ones() - lambda).cwiseAbs().maxCoeff();
}

// ||I - A^-1 A_bar||_2, the largest singular value.
template <typename Scalar, int N>
Scalar tde_norm2(const Mat<Scalar, N, N>& inertia, const Mat<Scalar, N, N>& nominal_inertia) {
  const Mat<Scalar, N, N> e = Mat<Scalar, N, N>::Identity() - inertia.llt().solve(nominal_inertia);
  Eigen::JacobiSVD<Mat<Scalar, N, N>> svd(e);
  return svd.singularValues()(0);
}

// ||I - A^-1 A_bar|| in the chosen norm.
template <typename Scalar, int N>
Scalar tde_stability_norm(const Mat<Scalar, N, N>& inertia, const Mat<Scalar, N, N>& nominal_inertia,
                          TdeNorm norm = TdeNorm::norm2) {
  return norm == TdeNorm::energy ? tde_energy_norm<Scalar, N>(inertia, nominal_inertia)
                                 : tde_norm2<Scalar, N>(inertia, nominal_inertia);
}

// A regular grid over a box of joint space: `points` samples per joint
// between lower and upper (inclusive); joint_points[i] > 0 overrides the count
// of joint i (1: the middle of its range only, e.g. a joint A(q) does not
// depend on).
template <typename Scalar, int N>
struct PostureGrid {
  Vec<Scalar, N> lower;
  Vec<Scalar, N> upper;
  int points = 5;
  std::array<int, N> joint_points{};  // 0: `points`

  int points_of(int i) const { return joint_points[i] > 0 ? joint_points[i] : points; }
  long size() const {
    long n = 1;
    for (int i = 0; i < N; ++i) n *= points_of(i);
    return n;
  }
  Vec<Scalar, N> at(long index) const {
    Vec<Scalar, N> q;
    for (int i = 0; i < N; ++i) {
      const int p = points_of(i);
      const long k = index % p;
      index /= p;
      const Scalar t = p > 1 ? Scalar(k) / Scalar(p - 1) : Scalar(0.5);
      q(i) = lower(i) + t * (upper(i) - lower(i));
    }
    return q;
  }
};

template <typename Scalar, int N>
struct NominalInertiaReport {
  Scalar scale = Scalar(0);           // chosen s (minimises the worst-case norm)
  Scalar worst_norm = Scalar(0);      // f(s) at the chosen scale
  Vec<Scalar, N> worst_posture;       // where f(s) is attained
  Scalar admissible_min = Scalar(0);  // f(s) < 1 for admissible_min < s < admissible_max
  Scalar admissible_max = Scalar(0);
  bool admissible = false;            // f(scale) < 1
  Mat<Scalar, N, N> nominal_inertia;          // A_bar = scale * shape
  Mat<Scalar, N, N> nominal_inertia_inverse;  // A_bar^-1
};

// Worst case of ||I - s A(q)^-1 A_0|| over the grid. `inertia_at(q)` returns A(q).
template <typename Scalar, int N, typename InertiaAt>
Scalar worst_tde_norm(InertiaAt&& inertia_at, const PostureGrid<Scalar, N>& grid, const Mat<Scalar, N, N>& shape,
                      Scalar s, TdeNorm norm, Vec<Scalar, N>* worst_posture = nullptr) {
  Scalar worst = Scalar(0);
  for (long k = 0; k < grid.size(); ++k) {
    const Vec<Scalar, N> q = grid.at(k);
    const Scalar v = tde_stability_norm<Scalar, N>(inertia_at(q), s * shape, norm);
    if (v > worst) {
      worst = v;
      if (worst_posture) *worst_posture = q;
    }
  }
  return worst;
}

// Chooses s minimising the worst case of `norm` over the grid, and the
// interval of s for which that worst case stays below 1.
template <typename Scalar, int N, typename InertiaAt>
NominalInertiaReport<Scalar, N> choose_nominal_inertia(InertiaAt&& inertia_at, const PostureGrid<Scalar, N>& grid,
                                                       const Mat<Scalar, N, N>& shape, TdeNorm norm) {
  auto f = [&](Scalar s) { return worst_tde_norm<Scalar, N>(inertia_at, grid, shape, s, norm); };
  // f is convex with f(0) = 1: bracket the minimiser, then golden-section search.
  Scalar hi = Scalar(1);
  while (f(hi) < Scalar(1) && hi < Scalar(1e6)) hi *= Scalar(2);
  Scalar a = Scalar(0), b = hi;
  const Scalar golden = Scalar(0.6180339887498949);
  for (int it = 0; it < 80; ++it) {
    const Scalar c = b - golden * (b - a);
    const Scalar d = a + golden * (b - a);
    if (f(c) < f(d)) b = d; else a = c;
  }
  NominalInertiaReport<Scalar, N> r;
  r.scale = (a + b) / Scalar(2);
  r.worst_norm = worst_tde_norm<Scalar, N>(inertia_at, grid, shape, r.scale, norm, &r.worst_posture);
  r.admissible = r.worst_norm < Scalar(1);
  if (r.admissible) {
    // Edges of {s : f(s) < 1} by bisection on each side of the minimiser.
    Scalar lo_in = r.scale, lo_out = Scalar(0);
    Scalar hi_in = r.scale, hi_out = hi;
    while (f(hi_out) < Scalar(1)) hi_out *= Scalar(2);
    for (int it = 0; it < 60; ++it) {
      const Scalar m1 = (lo_in + lo_out) / Scalar(2);
      if (f(m1) < Scalar(1)) lo_in = m1; else lo_out = m1;
      const Scalar m2 = (hi_in + hi_out) / Scalar(2);
      if (f(m2) < Scalar(1)) hi_in = m2; else hi_out = m2;
    }
    r.admissible_min = lo_in;
    r.admissible_max = hi_in;
  }
  r.nominal_inertia = r.scale * shape;
  r.nominal_inertia_inverse = r.nominal_inertia.llt().solve(Mat<Scalar, N, N>::Identity());
  return r;
}

}  // namespace osftde
