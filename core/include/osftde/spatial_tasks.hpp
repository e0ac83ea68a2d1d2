// Operational-space tasks of a spatial chain: tool position (3), tool
// orientation (3), and the joint tasks of joint_tasks.hpp.
//
// Orientation is carried as a rotation vector (axis * angle) so that it fits
// the common TaskReference; its Jacobian rows are the geometric (angular
// velocity) rows, and the error is log(R_d R^T) in world coordinates, which is
// the angular-velocity-consistent error for a PD law (eq. 21).
#pragma once

#include <cmath>

#include <Eigen/Geometry>

#include "osftde/joint_tasks.hpp"
#include "osftde/spatial_chain.hpp"

namespace osftde {

template <typename Scalar_, int N>
struct SpatialTaskContext {
  using Scalar = Scalar_;
  static constexpr int dof = N;
  SpatialKinematics<Scalar, N> kin;
  Vec<Scalar, N> q = Vec<Scalar, N>::Zero();
  Mat<Scalar, 6, N> jacobian = Mat<Scalar, 6, N>::Zero();  // tool, rows: linear then angular
  Vec<Scalar, 6> jdot_qdot = Vec<Scalar, 6>::Zero();       // only when requested
  // Forward kinematics' per-joint decisions, made once for the model at
  // planned_model (prepare_task_context); any other model is decided per call.
  ForwardKinematicsPlan<N> plan{};
  const SpatialChain<Scalar, N>* planned_model = nullptr;
};

// A controller calls this once, when it is built, with the model it keeps (and
// never changes): update_task_context then skips forward kinematics' per-joint
// decisions for that model.
template <typename Scalar, int N>
void prepare_task_context(const SpatialChain<Scalar, N>& model, SpatialTaskContext<Scalar, N>& ctx) {
  ctx.plan = plan_forward_kinematics(model);
  ctx.planned_model = &model;
}

template <typename Scalar, int N>
void update_task_context(const SpatialChain<Scalar, N>& model, const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd,
                         bool with_jdot_qdot, SpatialTaskContext<Scalar, N>& ctx) {
  ctx.q = q;
  if (ctx.planned_model == &model) {
    forward_kinematics(model, ctx.plan, q, ctx.kin);
  } else {
    forward_kinematics(model, q, ctx.kin);
  }
  ctx.jacobian = tool_jacobian(model, ctx.kin);
  if (with_jdot_qdot) {
    ctx.jdot_qdot = tool_jdot_qdot(model, ctx.kin, qd);
  } else {
    ctx.jdot_qdot.setZero();
  }
}

// log: rotation matrix -> rotation vector; exp: the inverse.
template <typename Scalar>
Vec3<Scalar> rotation_vector(const Mat3<Scalar>& r) {
  const Eigen::AngleAxis<Scalar> aa(r);
  return aa.angle() * aa.axis();
}
template <typename Scalar>
Mat3<Scalar> rotation_from_vector(const Vec3<Scalar>& v) {
  const Scalar angle = v.norm();
  if (!(angle > Scalar(0))) return Mat3<Scalar>::Identity();
  return Eigen::AngleAxis<Scalar>(angle, v / angle).toRotationMatrix();
}

struct ToolPositionTask {
  static constexpr int dim = 3;
  template <typename Scalar, int N>
  static Vec<Scalar, 3> value(const SpatialTaskContext<Scalar, N>& c) { return c.kin.tool_position; }
  template <typename Scalar, int N>
  static Mat<Scalar, 3, N> jacobian(const SpatialTaskContext<Scalar, N>& c) { return c.jacobian.template topRows<3>(); }
  template <typename Scalar, int N>
  static Vec<Scalar, 3> jdot_qdot(const SpatialTaskContext<Scalar, N>& c) { return c.jdot_qdot.template head<3>(); }
  template <typename Scalar>
  static Vec<Scalar, 3> error(const Vec<Scalar, 3>& desired, const Vec<Scalar, 3>& actual) { return desired - actual; }
};

struct ToolOrientationTask {
  static constexpr int dim = 3;
  template <typename Scalar, int N>
  static Vec<Scalar, 3> value(const SpatialTaskContext<Scalar, N>& c) { return rotation_vector(c.kin.tool_rotation); }
  template <typename Scalar, int N>
  static Mat<Scalar, 3, N> jacobian(const SpatialTaskContext<Scalar, N>& c) {
    return c.jacobian.template bottomRows<3>();
  }
  template <typename Scalar, int N>
  static Vec<Scalar, 3> jdot_qdot(const SpatialTaskContext<Scalar, N>& c) { return c.jdot_qdot.template tail<3>(); }
  // log(R_d R^T), both given as rotation vectors.
  template <typename Scalar>
  static Vec<Scalar, 3> error(const Vec<Scalar, 3>& desired, const Vec<Scalar, 3>& actual) {
    const Mat3<Scalar> e = rotation_from_vector(desired) * rotation_from_vector(actual).transpose();
    return rotation_vector(e);
  }
  // The same error with R taken from the context (what the controllers call,
  // task_stack.hpp): one exp and one log per step instead of value()'s log and
  // error()'s two exps.
  template <typename Scalar, int N>
  static Vec<Scalar, 3> error_at(const Vec<Scalar, 3>& desired, const SpatialTaskContext<Scalar, N>& c) {
    const Mat3<Scalar> e = rotation_from_vector(desired) * c.kin.tool_rotation.transpose();
    return rotation_vector(e);
  }
};

}  // namespace osftde
