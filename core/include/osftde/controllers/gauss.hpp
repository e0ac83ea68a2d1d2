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
//
// Contact (Sec. III-C; osftde/interaction.hpp has the modes and what each
// reads): each task chooses position (30), impedance (35)-(42) or hybrid
// (43)-(46) control through Config::interaction, and step(m, refs, wrench)
// takes the measured wrench. Two omissions of the paper are not copied:
//  - Impedance. Eqs. (39)-(42) apply Theorem 1 with F = -(C + G), but with
//    contact the plant is (34), M q-ddot = u - (C + G) - J^T F_C: the F of
//    Theorem 1 is -(C + G + J^T F_C). Without the J^T F_C term the arm
//    achieves x-ddot = M_d^-1 b + J-dot q-dot - J M^-1 J^T F_C, not the target
//    impedance (35). The law here uses F = -(C + G + J^T F_C) with the
//    measured F_C, u1 = u0 + C + G + J^T F_C; then (35) holds on the model
//    (test: ContactControllers). Task i's A = M_d J, b of (38) is solved as
//    A = J, b = M_d^-1 b (same solution, M_d invertible), i.e. with x**_i of
//    the OSFTDE paper's (20) in (30): one formula for both papers.
//  - Hybrid. Eq. (45) also takes F = -(C + G), and (46) then exerts no force
//    at all: X (I - X^+ X) = 0 with X = A_phi M^-1 N^-1/2, so the part
//    N^-1/2 (I - X^+ X) N^1/2 J_phi^T F_d produces no acceleration against
//    the constraint, and the constrained dynamics give F_C = 0 for every metric
//    (test: ContactControllers PaperHybridLawExertsNoForce). Gauss' principle
//    for the arm held by the constraint: the model's F carries the constraint
//    force the arm is to exert, F = -(C + G + J_phi^T F_d), with u1 = u0 + C +
//    G + J_phi^T F_d of (44); then u = u1 + N^-1/2 X^+ (b - A M^-1 u0), and
//    on the constrained model F_C = F_d along n and A_phi q-ddot = b_phi
//    exactly. It is feedforward in force: the measured wrench is not read
//    (an error of the model is a force error).
// In both, the contact enters as C + G + J^T F_C in place of C + G, so every
// metric's closed form (31)-(33) and the general law serve unchanged.
#pragma once

#include <array>
#include <tuple>
#include <utility>

#include "osftde/controller_common.hpp"
#include "osftde/gauss.hpp"
#include "osftde/interaction.hpp"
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
    Vec<Scalar, N> torque_limit = unstated_limits<Scalar, N>();  // [N m], required; also tau_max of the metric
    PseudoInverseSettings<Scalar> pseudo_inverse{};
    TaskInteractions<Scalar, Tasks...> interaction{};  // per task: position (default), impedance, hybrid
    SensorMount<Scalar> sensor{};                      // the force/torque sensor in the tool frame
  };

  // Settings a task cannot take (interactions_valid) make every step latch
  // fault_invalid_model, zero torque.
  explicit GaussController(const Config& config)
      : Base(config.torque_limit),
        config_(config),
        interaction_check_(check_interactions<Scalar, Tasks...>(config.interaction, kHybridAllowed)) {
    prepare_task_context(config_.model, context_);
  }

  const Config& config() const { return config_; }
  // New interaction settings between two steps (a task sequencer: approach,
  // then a contact mode once the tool touches), checked as the constructor
  // checks them: settings a task cannot take latch fault_invalid_model.
  void set_interaction(const TaskInteractions<Scalar, Tasks...>& interaction) {
    config_.interaction = interaction;
    interaction_check_ = check_interactions<Scalar, Tasks...>(interaction, kHybridAllowed);
  }
  const Context& context() const { return context_; }

  // Without a sensor reading (an invalid wrench): fine while no task reads one.
  StepOutput<Scalar, N> step(const JointMeasurement<Scalar, N>& m, const References& refs) {
    return step(m, refs, WrenchMeasurement<Scalar>{});
  }
  // With the sensor's reading. A task that reads it (impedance, sensed) and
  // gets an invalid or non-finite one latches fault_invalid_measurement, zero
  // torque: a stale force is not used, and guessing one is not safe.
  StepOutput<Scalar, N> step(const JointMeasurement<Scalar, N>& m, const References& refs,
                             const WrenchMeasurement<Scalar>& wrench);

 private:
  static constexpr std::array<int, sizeof...(Tasks)> dims_{Tasks::dim...};
  static constexpr int offset(std::size_t i) {
    int o = 0;
    for (std::size_t j = 0; j < i; ++j) o += dims_[j];
    return o;
  }

  // A = J (29) and b (30), one block of rows per task.
  // `contact` accumulates J_i^T F_C,i, the contact force of (34) each task's
  // mode puts in the model (measured for impedance, F_d n for hybrid).
  template <std::size_t... I>
  void stack_tasks(const Vec<Scalar, N>& qd, const References& refs, const BaseWrench<Scalar>& wrench,
                   Mat<Scalar, K, N>& a, Vec<Scalar, K>& b, Vec<Scalar, N>& contact, std::index_sequence<I...>) {
    (stack_task<I>(qd, refs, wrench, a, b, contact), ...);
  }

  template <std::size_t I>
  void stack_task(const Vec<Scalar, N>& qd, const References& refs, const BaseWrench<Scalar>& wrench,
                  Mat<Scalar, K, N>& a, Vec<Scalar, K>& b, Vec<Scalar, N>& contact) {
    using Task = std::tuple_element_t<I, std::tuple<Tasks...>>;
    constexpr int M = Task::dim;
    constexpr int row = offset(I);
    const Mat<Scalar, M, N> j = Task::jacobian(context_);
    const auto& ia = std::get<I>(config_.interaction);
    const Vec<Scalar, M> f_e = measured_task_force<Task>(ia, wrench);  // F_C,i as the mode reads it
    const Vec<Scalar, M> x_star = interaction_reference_acceleration<Task>(
        context_, j, std::get<I>(refs), std::get<I>(config_.gains), ia, f_e, qd);  // (25), (20), (24) or in-plane (21)
    a.template middleRows<M>(row) = j;
    b.template segment<M>(row) = end_effector_task_b<Scalar, M>(x_star, Task::jdot_qdot(context_));  // (30)
    if (ia.mode == TaskMode::hybrid) {
      contact.noalias() += j.transpose() * (ia.constraint_normal * ia.normal_force);  // J_phi^T F_d (44)
    } else if (ia.mode != TaskMode::position) {
      contact.noalias() += j.transpose() * f_e;  // J^T F_C (34)
    }
  }

  using Base::guard_;
  Config config_;
  static constexpr bool kHybridAllowed = true;  // the constraint of (43)-(46)
  InteractionCheck interaction_check_;          // of Config::interaction
  Context context_{};
};

// Out of the class (not inline): the shipped configurations are compiled once.
template <typename Model, typename... Tasks>
auto GaussController<Model, Tasks...>::step(const JointMeasurement<Scalar, N>& m, const References& refs,
                                            const WrenchMeasurement<Scalar>& wrench) -> StepOutput<Scalar, N> {
  StepOutput<Scalar, N> out;
  if (!interaction_check_.valid) {
    guard_.trip(StepStatus::fault_invalid_model, out);
    return out;
  }
  if (!this->admit(m, refs, out)) return out;
  if (interaction_check_.reads_wrench && !wrench_usable(wrench)) {
    guard_.trip(StepStatus::fault_invalid_measurement, out);
    return out;
  }
  update_task_context(config_.model, m.q, m.qd, /*with_jdot_qdot=*/true, context_);
  const BaseWrench<Scalar> base_wrench =
      interaction_check_.reads_wrench ? wrench_at_task_point(context_, config_.sensor, wrench) : BaseWrench<Scalar>{};

  Mat<Scalar, K, N> a;  // A = J (29)
  Vec<Scalar, K> b;     // b (30)
  Vec<Scalar, N> contact = Vec<Scalar, N>::Zero();  // J^T F_C (34)
  stack_tasks(m.qd, refs, base_wrench, a, b, contact, std::index_sequence_for<Tasks...>{});

  Mat<Scalar, N, N> inertia, inertia_inverse;  // M(q) and its inverse
  if (!this->model_inertia(config_.model, context_.kin, inertia, inertia_inverse, out)) return out;
  // C + G + J^T F_C = -F, the contact of (34) in the model (zero without contact tasks)
  const Vec<Scalar, N> c_plus_g = nonlinear_effects(config_.model, context_.kin, m.qd) + contact;
  Vec<Scalar, N> u0 = Vec<Scalar, N>::Zero();
  if (config_.posture.enabled) u0 = inertia * config_.posture.acceleration(m.q, m.qd);  // Sec. IV
  const Vec<Scalar, N> u1 = u0 + c_plus_g;

  Vec<Scalar, N> u;
  int lost = 0;
  Scalar conditioning = Scalar(1);  // of the matrix the metric's law pseudo-inverts (telemetry)
  switch (config_.metric) {
    case GaussMetric::inverse_inertia_squared:
      lost = resolved_acceleration_control_law<Scalar, N, K>(inertia, inertia_inverse, a, b, u0, c_plus_g, u,
                                                             config_.pseudo_inverse, &conditioning);  // (31)
      break;
    case GaussMetric::inverse_inertia:
      lost = operational_space_control_law<Scalar, N, K>(inertia_inverse, a, b, u0, c_plus_g, u,
                                                         config_.pseudo_inverse, &conditioning);  // (32)
      break;
    case GaussMetric::identity:
      lost = identity_metric_control_law<Scalar, N, K>(inertia_inverse, a, b, u1, c_plus_g, u,
                                                       config_.pseudo_inverse, &conditioning);  // (33)
      break;
    case GaussMetric::inverse_torque_limit:
      lost = torque_limit_metric_control_law<Scalar, N, K>(inertia_inverse, a, b, u1, c_plus_g, config_.torque_limit,
                                                           u, config_.pseudo_inverse, &conditioning);
      break;
    default:  // not a metric (a corrupt Config): no law to run
      guard_.trip(StepStatus::fault_invalid_model, out);
      return out;
  }
  guard_.finish(u, lost > 0, out, conditioning);
  return out;
}

// The configurations the product ships, compiled once (core/src/instances_*.cpp).
extern template class GaussController<SpatialChain<double, 7>, ToolPositionTask>;

}  // namespace osftde
