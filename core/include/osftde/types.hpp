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

// True when every coefficient is finite (no NaN, no infinity).
template <typename Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}

}  // namespace osftde
