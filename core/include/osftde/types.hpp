// Fixed-size Eigen aliases used throughout core/. Every size is known at
// compile time: nothing in core/ may use dynamic-size Eigen types.
#pragma once

#include <Eigen/Core>

namespace osftde {

template <typename Scalar, int Rows>
using Vec = Eigen::Matrix<Scalar, Rows, 1>;

template <typename Scalar, int Rows, int Cols>
using Mat = Eigen::Matrix<Scalar, Rows, Cols>;

template <typename Scalar>
using Vec2 = Vec<Scalar, 2>;

// pi as a constant of the language (M_PI is POSIX, absent under a strict newlib).
inline constexpr double kPi = 3.14159265358979323846;

// True when every coefficient is finite (no NaN, no infinity). x * 0 is 0 for
// a finite x and NaN for NaN or +-inf, so the sum is 0 exactly when all are
// finite (no overflow, unlike summing x itself). Branch-free and vectorised:
// Eigen's allFinite() compares x - x with itself coefficient by coefficient
// through an unrolled chain of branches, several times the instructions on the
// control path's small vectors. (Like allFinite(), wrong under -ffast-math.)
template <typename Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  using Scalar = typename Derived::Scalar;
  return (m.array() * Scalar(0)).sum() == Scalar(0);
}

}  // namespace osftde
