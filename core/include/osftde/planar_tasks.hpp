// Operational-space tasks of a planar chain. A task says what x_i(q) is, its
// Jacobian J_i, J-dot_i q-dot, and how the error x_id - x_i is formed.
#pragma once

#include <cmath>

#include "osftde/planar_chain.hpp"

namespace osftde {

// Everything the tasks of one control step read, computed once per step.
template <typename Scalar, int N>
struct PlanarTaskContext {
  PlanarKinematics<Scalar, N> kin;
  Vec<Scalar, N> q;
  Vec<Scalar, 3> pose;             // end-effector (x, y, phi)
  Mat<Scalar, 3, N> jacobian;      // of the pose
  Vec<Scalar, 3> jdot_qdot;        // of the pose; only when requested
};

template <typename Scalar, int N>
void update_task_context(const PlanarChain<Scalar, N>& model, const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd,
                         bool with_jdot_qdot, PlanarTaskContext<Scalar, N>& ctx) {
  ctx.q = q;
  forward_kinematics(model, q, ctx.kin);
  ctx.pose = end_effector_pose(ctx.kin);
  ctx.jacobian = end_effector_jacobian(ctx.kin);
  if (with_jdot_qdot) {
    ctx.jdot_qdot = end_effector_jdot_qdot(model, ctx.kin, qd);
  } else {
    ctx.jdot_qdot.setZero();
  }
}

// Wraps an angle difference into (-pi, pi].
template <typename Scalar>
Scalar wrap_angle(Scalar a) {
  using std::atan2;
  using std::cos;
  using std::sin;
  return atan2(sin(a), cos(a));
}

// End-effector position (x, y).
struct EndEffectorPositionTask {
  static constexpr int dim = 2;
  template <typename Scalar, int N>
  static Vec<Scalar, 2> value(const PlanarTaskContext<Scalar, N>& c) { return c.pose.template head<2>(); }
  template <typename Scalar, int N>
  static Mat<Scalar, 2, N> jacobian(const PlanarTaskContext<Scalar, N>& c) {
    return c.jacobian.template topRows<2>();
  }
  template <typename Scalar, int N>
  static Vec<Scalar, 2> jdot_qdot(const PlanarTaskContext<Scalar, N>& c) { return c.jdot_qdot.template head<2>(); }
  template <typename Scalar>
  static Vec<Scalar, 2> error(const Vec<Scalar, 2>& desired, const Vec<Scalar, 2>& actual) { return desired - actual; }
};

// End-effector orientation phi (absolute angle of the last link).
struct EndEffectorOrientationTask {
  static constexpr int dim = 1;
  template <typename Scalar, int N>
  static Vec<Scalar, 1> value(const PlanarTaskContext<Scalar, N>& c) { return c.pose.template tail<1>(); }
  template <typename Scalar, int N>
  static Mat<Scalar, 1, N> jacobian(const PlanarTaskContext<Scalar, N>& c) { return c.jacobian.template bottomRows<1>(); }
  template <typename Scalar, int N>
  static Vec<Scalar, 1> jdot_qdot(const PlanarTaskContext<Scalar, N>& c) { return c.jdot_qdot.template tail<1>(); }
  template <typename Scalar>
  static Vec<Scalar, 1> error(const Vec<Scalar, 1>& desired, const Vec<Scalar, 1>& actual) {
    return Vec<Scalar, 1>(wrap_angle(desired(0) - actual(0)));
  }
};

// Joint posture q (all N joints), usually the lowest priority.
template <int N>
struct JointPostureTask {
  static constexpr int dim = N;
  template <typename Scalar>
  static Vec<Scalar, N> value(const PlanarTaskContext<Scalar, N>& c) { return c.q; }
  template <typename Scalar>
  static Mat<Scalar, N, N> jacobian(const PlanarTaskContext<Scalar, N>&) { return Mat<Scalar, N, N>::Identity(); }
  template <typename Scalar>
  static Vec<Scalar, N> jdot_qdot(const PlanarTaskContext<Scalar, N>&) { return Vec<Scalar, N>::Zero(); }
  template <typename Scalar>
  static Vec<Scalar, N> error(const Vec<Scalar, N>& desired, const Vec<Scalar, N>& actual) { return desired - actual; }
};

// Single joint angle q_j (for tests with many one-dimensional tasks).
template <int J>
struct JointAngleTask {
  static constexpr int dim = 1;
  template <typename Scalar, int N>
  static Vec<Scalar, 1> value(const PlanarTaskContext<Scalar, N>& c) { return Vec<Scalar, 1>(c.q(J)); }
  template <typename Scalar, int N>
  static Mat<Scalar, 1, N> jacobian(const PlanarTaskContext<Scalar, N>&) {
    static_assert(J < N, "joint index out of range");
    Mat<Scalar, 1, N> j = Mat<Scalar, 1, N>::Zero();
    j(0, J) = Scalar(1);
    return j;
  }
  template <typename Scalar, int N>
  static Vec<Scalar, 1> jdot_qdot(const PlanarTaskContext<Scalar, N>&) { return Vec<Scalar, 1>::Zero(); }
  template <typename Scalar>
  static Vec<Scalar, 1> error(const Vec<Scalar, 1>& desired, const Vec<Scalar, 1>& actual) { return desired - actual; }
};

}  // namespace osftde
