// Model-based Operational Space Formulation (OSFTDE paper, eqs. (34)-(37);
// Khatib 1987, Sentis and Khatib 2004): the baseline OSFTDE is measured against.
//
//   Gamma = sum_i J_i|prev(i)^T F_i                                          (34)
//   F_i   = Lambda_hat_i (x**_i - x-ddot_i,bias) + mu_hat_i + rho_hat_i      (35)
//   mu_hat_i + rho_hat_i = (J_i|prev(i)^{A_hat+})^T (b + g) - Lambda_hat_i J-dot_i|prev(i) q-dot   (36)
//   N_prev(i) from A_hat(q), eq. (37)
//
// A_hat(q), b and g come from the controller's own model (which may be wrong:
// that is the point of the comparison). The projected J-dot_i|prev(i) q-dot of
// (36) cancels against the same term inside the bias acceleration (18), so
//   x** - x-ddot_bias - J-dot_i|prev(i) q-dot = x** - J-dot_i q-dot - J_i q-ddot_prev(i),
// with q-ddot_prev(i) = sum_{j<i} J_j|prev(j)^{A+} a_j the joint acceleration the
// higher-priority tasks command; only the plain task J-dot_i q-dot is needed.
// Friction (eta_hat) and contact forces (F_ei) are not modelled here.
#pragma once

#include <tuple>

#include "osftde/controller_common.hpp"
#include "osftde/task_stack.hpp"

namespace osftde {

template <typename Model, typename... Tasks>
class OsfController : public ControllerBase<Model, Tasks...> {
  using Base = ControllerBase<Model, Tasks...>;

 public:
  using typename Base::Gains;
  using typename Base::References;
  using typename Base::Scalar;
  static constexpr int N = Base::N;  // not a using-declaration: clang then rejects the out-of-line step()
  using Stack = TaskStack<Model, Tasks...>;

  struct Config {
    Model inertia_model;    // A_hat(q) is computed from this
    Model nonlinear_model;  // b_hat + g_hat are computed from this (usually the same model)
    Gains gains{};
    Vec<Scalar, N> torque_limit = unstated_limits<Scalar, N>();  // [N m], required (none: every step faults)
    NullSpacePosture<Scalar, N> posture{};  // optional behaviour in the residual null space
    // The task inertias' damping threshold, as OsftdeController's (in (0, 1), else every step faults;
    // 1e-2: at 1e-3 a 110 N m torque step gets through at the stretched Panda's singular posture).
    Scalar singularity_damping = Scalar(1e-2);
  };

  explicit OsfController(const Config& config)
      : Base(config.torque_limit), config_(config), damping_valid_(stack_.hierarchy.set_damping_threshold(config.singularity_damping)) {
    prepare_task_context(config_.inertia_model, stack_.context);
  }

  const Stack& stack() const { return stack_; }

  StepOutput<Scalar, N> step(const JointMeasurement<Scalar, N>& m, const References& refs);

 private:
  using Base::guard_;
  Config config_;
  Stack stack_{};
  bool damping_valid_;  // after stack_, whose hierarchy its initialiser sets
};

// Out of the class (not inline): the shipped configurations are compiled once.
template <typename Model, typename... Tasks>
auto OsfController<Model, Tasks...>::step(const JointMeasurement<Scalar, N>& m, const References& refs)
    -> StepOutput<Scalar, N> {
  StepOutput<Scalar, N> out;
  if (!damping_valid_) {
    guard_.trip(StepStatus::fault_invalid_model, out);
    return out;
  }
  if (!this->admit(m, refs, out)) return out;
  update_task_context(config_.inertia_model, m.q, m.qd, /*with_jdot_qdot=*/true, stack_.context);
  stack_.load_jacobians();

  Mat<Scalar, N, N> inertia, inertia_inverse;  // A_hat(q) and its inverse
  if (!this->model_inertia(config_.inertia_model, stack_.context.kin, inertia, inertia_inverse, out)) return out;
  stack_.hierarchy.update(inertia_inverse);
  const Vec<Scalar, N> nonlinear = nonlinear_effects(config_.nonlinear_model, stack_.context.kin, m.qd);  // b + g

  Vec<Scalar, N> tau = Vec<Scalar, N>::Zero();
  Vec<Scalar, N> higher_priority_acceleration = Vec<Scalar, N>::Zero();
  stack_.hierarchy.for_each_level([&](const auto& level, auto index) {
    constexpr int I = decltype(index)::value;
    using Task = typename Stack::template Task<I>;
    constexpr int M = Task::dim;
    const Vec<Scalar, M> x_star = task_reference_acceleration<Task>(stack_.context, level.jacobian, std::get<I>(refs),
                                                                    std::get<I>(config_.gains), m.qd);  // (21)
    const Vec<Scalar, M> a =
        x_star - Task::jdot_qdot(stack_.context) - level.jacobian * higher_priority_acceleration;
    const Vec<Scalar, M> force =
        level.task_inertia * a + level.dynamically_consistent_inverse.transpose() * nonlinear;  // (35)-(36)
    tau.noalias() += level.task_consistent_jacobian.transpose() * force;                      // (34)
    higher_priority_acceleration.noalias() += level.dynamically_consistent_inverse * a;
  });
  if (config_.posture.enabled) {
    // Null-space posture behaviour with full model compensation there:
    //   Gamma += N_prev(k+1)^T [A_hat (K_P0 (q_rest - q) - K_D0 q-dot) + b + g]
    // (with one task this is the Gauss law with N = M^-1, eq. 32 of Peters et al.).
    const Vec<Scalar, N> posture_force = inertia * config_.posture.acceleration(m.q, m.qd) + nonlinear;
    tau += stack_.hierarchy.residual_null_space_projector_transpose_times(posture_force);
  }
  guard_.finish(tau, stack_.any_singular(), out, stack_.conditioning());
  return out;
}

// The configurations the product ships, compiled once (core/src/instances_*.cpp).
extern template class OsfController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
extern template class OsfController<SpatialChain<double, 7>, ToolPositionTask>;
extern template class OsfController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask>;

}  // namespace osftde
