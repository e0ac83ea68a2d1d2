// Joint-space tracking for an overactuated arm (Peters et al. 2005, Sec.
// III-A2, eqs. 20-24): p > n actuators act on the joints through a constant
// actuation matrix D (n x p), D u = M(q) q-ddot + C + G (20); for the paper's
// 2-DOF arm with an agonist-antagonist pair per joint, on moment arm l,
//   D = [ -l  +l   0   0 ;
//          0   0  -l  +l ]                                              (21)
// The task is the joint attractor A = I, b = q-ddot_d + K_D (q-dot_d - q-dot)
// + K_P (q_d - q) ((15)-(17), the sign of (15)), and the law is Theorem 1 with
// the actuation (gauss_control_law_actuated, osftde/gauss.hpp):
//   u = u1 + N^-1/2 (M^-1 D N^-1/2)^+ (b + M^-1 (C + G - D u1))
// for the metric N = diag(w) (w > 0, per actuator) and u1 = the actuators'
// pretension. It meets D u = M b + C + G exactly (D of full row rank) and,
// of all such u, minimises (u - u1)^T N (u - u1):
//   u = u1 + N^-1 D^T (D N^-1 D^T)^-1 (M b + C + G - D u1)   (the weighted pseudo-inverse)
// With N = I, u1 = 0 it is the paper's (23)-(24), u = D^+ (M b + C + G) (tested).
//
// What the paper leaves out: (22) writes M~ = D^+ M and M~^-1/2, but D^+ M is
// p x n, not square, so (22) as printed has no meaning; Theorem 1 with D (the
// general law above) is what gives (23)-(24). (23) also prints -K_P (q_d - q),
// the sign slip of (17). And a muscle only pulls (u >= 0): D^+ tau of a pair
// is (-tau/2l, +tau/2l), one of them negative, for any tau != 0. A pretension
// u1 = c 1 (D 1 = 0 for the pairs) lifts both to c -/+ tau/2l, which the metric
// leaves as it is; the law does not enforce u >= 0 (a scenario reports it).
//
// The guarantees of the other controllers: fixed size, no allocation; a
// non-finite q, q-dot or reference, or result latches a fault with zero
// commands; the commands are clamped to actuator_limit (torque_saturated).
#pragma once

#include "osftde/controller_common.hpp"
#include "osftde/gauss.hpp"

namespace osftde {

template <typename Model, int P>
class OveractuatedController {
 public:
  using Scalar = typename Model::ScalarType;
  static constexpr int N = Model::dof;
  static_assert(P >= N, "an overactuated arm has at least as many actuators as joints");
  using Kinematics = typename model_traits<Model>::Kinematics;
  using Reference = TaskReference<Scalar, N>;

  struct Config {
    Model model;                                                      // M(q), C + G
    Mat<Scalar, N, P> actuation = Mat<Scalar, N, P>::Zero();          // D of (20)
    Vec<Scalar, P> metric = Vec<Scalar, P>::Ones();                   // N = diag(w), w > 0
    Vec<Scalar, P> pretension = Vec<Scalar, P>::Zero();               // u1
    PositionGains<Scalar, N> gains{};                                 // K_P, K_D of (17)
    Vec<Scalar, P> actuator_limit = unstated_limits<Scalar, P>();  // required (none: every step faults)
    PseudoInverseSettings<Scalar> pseudo_inverse{};
  };

  // A D that is not finite, a metric that is not positive and finite or
  // actuator limits not stated make every step latch fault_invalid_model.
  explicit OveractuatedController(const Config& config)
      : config_(config),
        guard_(config.actuator_limit),
        metric_inverse_sqrt_(config.metric.cwiseSqrt().cwiseInverse().asDiagonal()),
        valid_(all_finite(config.actuation) && all_finite(config.pretension) && all_finite(config.metric) &&
               (config.metric.array() > Scalar(0)).all() && guard_.limits_stated()) {}

  const Config& config() const { return config_; }
  void reset() { guard_.reset(); }
  bool faulted() const { return guard_.faulted(); }

  StepOutput<Scalar, P> step(const JointMeasurement<Scalar, N>& m, const Reference& ref);

 private:
  Config config_;
  SafetyGuard<Scalar, P> guard_;
  Mat<Scalar, P, P> metric_inverse_sqrt_;  // N^-1/2 = diag(1/sqrt(w))
  bool valid_;
  Kinematics kin_{};
};

template <typename Model, int P>
auto OveractuatedController<Model, P>::step(const JointMeasurement<Scalar, N>& m, const Reference& ref)
    -> StepOutput<Scalar, P> {
  StepOutput<Scalar, P> out;
  if (guard_.faulted()) {
    guard_.trip(guard_.fault(), out);
    return out;
  }
  if (!valid_) {
    guard_.trip(StepStatus::fault_invalid_model, out);
    return out;
  }
  if (!all_finite(m.q) || !all_finite(m.qd)) {
    guard_.trip(StepStatus::fault_invalid_measurement, out);
    return out;
  }
  if (!all_finite(ref.position) || !all_finite(ref.velocity) || !all_finite(ref.acceleration)) {
    guard_.trip(StepStatus::fault_invalid_reference, out);
    return out;
  }
  forward_kinematics(config_.model, m.q, kin_);
  const Mat<Scalar, N, N> inertia = mass_matrix(config_.model, kin_);
  Mat<Scalar, N, N> inertia_inverse;
  if (!spd_inverse<Scalar, N>(inertia, inertia_inverse)) {
    guard_.trip(StepStatus::fault_invalid_model, out);
    return out;
  }
  const Vec<Scalar, N> f = -nonlinear_effects(config_.model, kin_, m.qd);  // F = -(C + G) (1)
  const Vec<Scalar, N> b = joint_task_acceleration<Scalar, N>(ref.position, ref.velocity, ref.acceleration, m.q,
                                                              m.qd, config_.gains.kp, config_.gains.kv);  // (17)
  Vec<Scalar, P> u;
  const int damped = gauss_control_law_actuated<Scalar, N, N, P>(Mat<Scalar, N, N>::Identity(), b, inertia_inverse,
                                                                 f, config_.actuation, metric_inverse_sqrt_,
                                                                 config_.pretension, u, config_.pseudo_inverse);  // (6), (12), (20)
  guard_.finish(u, damped > 0, out);
  return out;
}

// The configuration the product ships (the paper's 2-DOF arm with two
// agonist-antagonist pairs, eq. 21), compiled once (core/src/instances_overactuated.cpp).
extern template class OveractuatedController<PlanarChain<double, 2>, 4>;
// And with a biarticular pair added (P = 6, the overactuated scenario).
extern template class OveractuatedController<PlanarChain<double, 2>, 6>;

}  // namespace osftde
