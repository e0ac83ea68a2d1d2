// Operational-space tasks of a planar chain. A task says what x_i(q) is, its
// Jacobian J_i, J-dot_i q-dot, and how the error x_id - x_i is formed.
#pragma once

#include <cmath>

#include "osftde/joint_tasks.hpp"
#include "osftde/planar_chain.hpp"

namespace osftde {

// Everything the tasks of one control step read, computed once per step.
template <typename Scalar_, int N>
struct PlanarTaskContext {
  using Scalar = Scalar_;
  static constexpr int dof = N;
  PlanarKinematics<Scalar, N> kin;
  Vec<Scalar, N> q = Vec<Scalar, N>::Zero();
  Vec<Scalar, 3> pose = Vec<Scalar, 3>::Zero();               // end-effector (x, y, phi)
  Mat<Scalar, 3, N> jacobian = Mat<Scalar, 3, N>::Zero();     // of the pose
  Vec<Scalar, 3> jdot_qdot = Vec<Scalar, 3>::Zero();          // of the pose; only when requested
};

// The planar chain's kinematics has no per-joint decisions to make in advance.
template <typename Scalar, int N>
void prepare_task_context(const PlanarChain<Scalar, N>&, PlanarTaskContext<Scalar, N>&) {}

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

}  // namespace osftde
