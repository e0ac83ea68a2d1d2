// Non-dynamically-consistent baseline (the OSFTDE paper's Fig. 2(a)): each
// task force is computed with the model-based task inertia, but lower-priority
// torques are projected with the Moore-Penrose (kinematic) null-space
// projector, eq. (8) with the identity in place of A^-1:
//   Gamma = sum_i N#_prev(i)^T J_i^T Lambda_i (x**_i - J-dot_i q-dot) + b + g,
//   Lambda_i = (J_i A^-1 J_i^T)^-1,  N#_prev(i+1) = N#_prev(i) - J_i|prev(i)^+ J_i|prev(i).
// Because N#^T J^T does not satisfy (7), the lower-priority torques accelerate
// the higher-priority tasks: the coupling the dynamically consistent projector
// removes.
#pragma once

#include <tuple>

#include "osftde/controller_common.hpp"
#include "osftde/task_stack.hpp"

namespace osftde {

template <typename Model, typename... Tasks>
class PseudoInverseController : public ControllerBase<Model, Tasks...> {
  using Base = ControllerBase<Model, Tasks...>;

 public:
  using typename Base::Gains;
  using typename Base::References;
  using typename Base::Scalar;
  static constexpr int N = Base::N;  // not a using-declaration: clang then rejects the out-of-line step()
  using Stack = TaskStack<Model, Tasks...>;

  struct Config {
    Model model;
    Gains gains{};
    Vec<Scalar, N> torque_limit = unstated_limits<Scalar, N>();  // [N m], required (none: every step faults)
  };

  explicit PseudoInverseController(const Config& config) : Base(config.torque_limit), config_(config) {
    prepare_task_context(config_.model, stack_.context);
  }

  StepOutput<Scalar, N> step(const JointMeasurement<Scalar, N>& m, const References& refs);

 private:
  using Base::guard_;
  Config config_;
  Stack stack_{};
};

// Out of the class (not inline): the shipped configurations are compiled once.
template <typename Model, typename... Tasks>
auto PseudoInverseController<Model, Tasks...>::step(const JointMeasurement<Scalar, N>& m, const References& refs)
    -> StepOutput<Scalar, N> {
  StepOutput<Scalar, N> out;
  if (!this->admit(m, refs, out)) return out;
  update_task_context(config_.model, m.q, m.qd, /*with_jdot_qdot=*/true, stack_.context);
  stack_.load_jacobians();
  stack_.hierarchy.update(Mat<Scalar, N, N>::Identity());  // kinematic (Moore-Penrose) projectors

  Mat<Scalar, N, N> inertia, inertia_inverse;  // A_hat(q) and its inverse
  if (!this->model_inertia(config_.model, stack_.context.kin, inertia, inertia_inverse, out)) return out;

  Vec<Scalar, N> tau = nonlinear_effects(config_.model, stack_.context.kin, m.qd);  // b + g
  bool singular = false;
  Scalar conditioning = stack_.conditioning();
  stack_.hierarchy.for_each_level([&](const auto& level, auto index) {
    constexpr int I = decltype(index)::value;
    using Task = typename Stack::template Task<I>;
    constexpr int M = Task::dim;
    const Vec<Scalar, M> x_star = task_reference_acceleration<Task>(stack_.context, level.jacobian, std::get<I>(refs),
                                                                    std::get<I>(config_.gains), m.qd);  // (21)
    const Mat<Scalar, M, M> lambda_inverse = level.jacobian * inertia_inverse * level.jacobian.transpose();
    Mat<Scalar, M, M> lambda;
    const Scalar reference = level.jacobian.rowwise().squaredNorm().maxCoeff() * inertia_inverse.diagonal().maxCoeff();
    Scalar level_conditioning;
    singular = damped_task_inertia<Scalar, M>(lambda_inverse, reference, lambda, level_conditioning) > 0 || singular;
    if (level_conditioning < conditioning) conditioning = level_conditioning;
    const Vec<Scalar, M> force = lambda * (x_star - Task::jdot_qdot(stack_.context));
    tau += stack_.hierarchy.template null_space_projector_transpose_times<I>(level.jacobian.transpose() * force);
  });
  guard_.finish(tau, singular || stack_.any_singular(), out, conditioning);
  return out;
}

// The configurations the product ships, compiled once (core/src/instances_*.cpp).
extern template class PseudoInverseController<PlanarChain<double, 3>, EndEffectorPositionTask,
                                              EndEffectorOrientationTask>;

}  // namespace osftde
