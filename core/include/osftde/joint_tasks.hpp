// Joint-space tasks, for any robot model: the context of a step only needs to
// expose its joint positions `q` and its `Scalar`.
#pragma once

#include "osftde/types.hpp"

namespace osftde {

// Joint posture q (all N joints), usually the lowest priority.
template <int N>
struct JointPostureTask {
  static constexpr int dim = N;
  template <typename Ctx>
  static Vec<typename Ctx::Scalar, N> value(const Ctx& c) { return c.q; }
  template <typename Ctx>
  static Mat<typename Ctx::Scalar, N, N> jacobian(const Ctx&) { return Mat<typename Ctx::Scalar, N, N>::Identity(); }
  template <typename Ctx>
  static Vec<typename Ctx::Scalar, N> jdot_qdot(const Ctx&) { return Vec<typename Ctx::Scalar, N>::Zero(); }
  template <typename Scalar>
  static Vec<Scalar, N> error(const Vec<Scalar, N>& desired, const Vec<Scalar, N>& actual) { return desired - actual; }
};

// Single joint angle q_j (for tests with many one-dimensional tasks).
template <int J>
struct JointAngleTask {
  static constexpr int dim = 1;
  template <typename Ctx>
  static Vec<typename Ctx::Scalar, 1> value(const Ctx& c) { return Vec<typename Ctx::Scalar, 1>(c.q(J)); }
  template <typename Ctx>
  static Mat<typename Ctx::Scalar, 1, Ctx::dof> jacobian(const Ctx&) {
    static_assert(J < Ctx::dof, "joint index out of range");
    Mat<typename Ctx::Scalar, 1, Ctx::dof> j = Mat<typename Ctx::Scalar, 1, Ctx::dof>::Zero();
    j(0, J) = typename Ctx::Scalar(1);
    return j;
  }
  template <typename Ctx>
  static Vec<typename Ctx::Scalar, 1> jdot_qdot(const Ctx&) { return Vec<typename Ctx::Scalar, 1>::Zero(); }
  template <typename Scalar>
  static Vec<Scalar, 1> error(const Vec<Scalar, 1>& desired, const Vec<Scalar, 1>& actual) { return desired - actual; }
};

}  // namespace osftde
