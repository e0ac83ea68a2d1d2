// End-effector controllers of the Gauss-principle family (Peters et al. 2005,
// Sec. III-B and the evaluation of Sec. IV): one task A q-ddot = b stacked from
// the given task types (A = J, b from eq. 30), the null-space posture command
// u0 = M (K_P0 (q_rest - q) - K_D0 q-dot) with gravity, Coriolis and
// centrifugal compensation u1 = u0 + C + G, and the metric chosen per
// controller:
//   M^-2             resolved-acceleration kinematic control, eq. (31)
//   M^-1             Khatib's operational-space control, eq. (32)
//   I                identity metric, eq. (33)
//   diag(1/tau_max)  torque-limit metric (Sec. III-B3)
// M(q), C + G and J-dot q-dot come from the controller's model (which may be
// wrong: that is what the experiment measures). The tasks are not prioritised:
// Gauss' principle meets all rows of A at once.
#pragma once

#include <array>
#include <tuple>
#include <utility>

#include "osftde/controller_common.hpp"
#include "osftde/gauss.hpp"
#include "osftde/task_stack.hpp"

namespace osftde {

template <typename Model, typename... Tasks>
class GaussController : public ControllerBase<Model, Tasks...> {
  using Base = ControllerBase<Model, Tasks...>;

 public:
  using typename Base::Gains;
  using typename Base::References;
  using typename Base::Scalar;
  static constexpr int N = Base::N;  // not a using-declaration: clang then rejects the out-of-line step()
  static constexpr int K = (Tasks::dim + ...);  // rows of the stacked task
  using Context = typename model_traits<Model>::Context;

  struct Config {
    Model model;  // M(q), C + G, J and J-dot q-dot are computed from this
    GaussMetric metric = GaussMetric::inverse_inertia;
    Gains gains{};                           // K_P, K_D of eq. (25) per task
    NullSpacePosture<Scalar, N> posture{};   // u0 (disabled: u0 = 0, u1 = C + G)
    Vec<Scalar, N> torque_limit = Vec<Scalar, N>::Constant(Scalar(1e3));  // also tau_max of the metric
    PseudoInverseSettings<Scalar> pseudo_inverse{};
  };

  explicit GaussController(const Config& config) : Base(config.torque_limit), config_(config) {
    prepare_task_context(config_.model, context_);
  }

  const Config& config() const { return config_; }
  const Context& context() const { return context_; }

  StepOutput<Scalar, N> step(const JointMeasurement<Scalar, N>& m, const References& refs);

 private:
  static constexpr std::array<int, sizeof...(Tasks)> dims_{Tasks::dim...};
  static constexpr int offset(std::size_t i) {
    int o = 0;
    for (std::size_t j = 0; j < i; ++j) o += dims_[j];
    return o;
  }

  // A = J (29) and b (30), one block of rows per task.
  template <std::size_t... I>
  void stack_tasks(const Vec<Scalar, N>& qd, const References& refs, Mat<Scalar, K, N>& a, Vec<Scalar, K>& b,
                   std::index_sequence<I...>) {
    (stack_task<I>(qd, refs, a, b), ...);
  }

  template <std::size_t I>
  void stack_task(const Vec<Scalar, N>& qd, const References& refs, Mat<Scalar, K, N>& a, Vec<Scalar, K>& b) {
    using Task = std::tuple_element_t<I, std::tuple<Tasks...>>;
    constexpr int M = Task::dim;
    constexpr int row = offset(I);
    const Mat<Scalar, M, N> j = Task::jacobian(context_);
    const Vec<Scalar, M> x_star =
        task_reference_acceleration<Task>(context_, j, std::get<I>(refs), std::get<I>(config_.gains), qd);  // (25)
    a.template middleRows<M>(row) = j;
    b.template segment<M>(row) = end_effector_task_b<Scalar, M>(x_star, Task::jdot_qdot(context_));  // (30)
  }

  using Base::guard_;
  Config config_;
  Context context_{};
};

// Out of the class (not inline): the shipped configurations are compiled once.
template <typename Model, typename... Tasks>
auto GaussController<Model, Tasks...>::step(const JointMeasurement<Scalar, N>& m, const References& refs)
    -> StepOutput<Scalar, N> {
  StepOutput<Scalar, N> out;
  if (!this->admit(m, refs, out)) return out;
  update_task_context(config_.model, m.q, m.qd, /*with_jdot_qdot=*/true, context_);

  Mat<Scalar, K, N> a;  // A = J (29)
  Vec<Scalar, K> b;     // b (30)
  stack_tasks(m.qd, refs, a, b, std::index_sequence_for<Tasks...>{});

  Mat<Scalar, N, N> inertia, inertia_inverse;  // M(q) and its inverse
  if (!this->model_inertia(config_.model, context_.kin, inertia, inertia_inverse, out)) return out;
  const Vec<Scalar, N> c_plus_g = nonlinear_effects(config_.model, context_.kin, m.qd);  // C + G = -F
  Vec<Scalar, N> u0 = Vec<Scalar, N>::Zero();
  if (config_.posture.enabled) u0 = inertia * config_.posture.acceleration(m.q, m.qd);  // Sec. IV
  const Vec<Scalar, N> u1 = u0 + c_plus_g;

  Vec<Scalar, N> u;
  int lost = 0;
  switch (config_.metric) {
    case GaussMetric::inverse_inertia_squared:
      lost = resolved_acceleration_control_law<Scalar, N, K>(inertia, inertia_inverse, a, b, u0, c_plus_g, u,
                                                             config_.pseudo_inverse);  // (31)
      break;
    case GaussMetric::inverse_inertia:
      lost = operational_space_control_law<Scalar, N, K>(inertia_inverse, a, b, u0, c_plus_g, u,
                                                         config_.pseudo_inverse);  // (32)
      break;
    case GaussMetric::identity:
      lost = identity_metric_control_law<Scalar, N, K>(inertia_inverse, a, b, u1, c_plus_g, u,
                                                       config_.pseudo_inverse);  // (33)
      break;
    case GaussMetric::inverse_torque_limit:
      lost = torque_limit_metric_control_law<Scalar, N, K>(inertia_inverse, a, b, u1, c_plus_g,
                                                           config_.torque_limit, u, config_.pseudo_inverse);
      break;
  }
  guard_.finish(u, lost > 0, out);
  return out;
}

// The configurations the product ships, compiled once (core/src/instances_*.cpp).
extern template class GaussController<SpatialChain<double, 7>, ToolPositionTask>;

}  // namespace osftde
