// What every controller step reads and returns, and the safety reaction shared
// by all controllers: a non-finite measurement, reference or result latches a
// fault and commands zero torque (safe torque off) until reset(); a finite
// torque is clamped to the joint limits and reported as saturated.
#pragma once

#include <limits>

#include <tuple>

#include "osftde/linalg.hpp"
#include "osftde/planar_tasks.hpp"
#include "osftde/spatial_tasks.hpp"
#include "osftde/reference.hpp"
#include "osftde/step_types.hpp"
#include "osftde/types.hpp"

namespace osftde {

template <typename Model>
struct model_traits;

template <typename Scalar, int N>
struct model_traits<PlanarChain<Scalar, N>> {
  using Context = PlanarTaskContext<Scalar, N>;
  using Kinematics = PlanarKinematics<Scalar, N>;
};

template <typename Scalar, int N>
struct model_traits<SpatialChain<Scalar, N>> {
  using Context = SpatialTaskContext<Scalar, N>;
  using Kinematics = SpatialKinematics<Scalar, N>;
};

// Joint-posture behaviour in the null space left by all tasks (no task inertia
// of its own, nothing to invert): a PD toward a rest posture, as the Gauss
// paper's u0 = M (K_P0 (q_rest - q) - K_D0 q-dot) (Sec. IV). Each controller
// maps the acceleration below through its own inertia and projector.
template <typename Scalar, int N>
struct NullSpacePosture {
  bool enabled = false;
  Vec<Scalar, N> rest = Vec<Scalar, N>::Zero();  // q_rest
  Vec<Scalar, N> kp = Vec<Scalar, N>::Zero();    // K_P0 [1/s^2]
  Vec<Scalar, N> kv = Vec<Scalar, N>::Zero();    // K_D0 [1/s]

  // K_P0 (q_rest - q) - K_D0 q-dot
  Vec<Scalar, N> acceleration(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd) const {
    return kp.cwiseProduct(rest - q) - kv.cwiseProduct(qd);
  }
  bool finite() const { return all_finite(rest) && all_finite(kp) && all_finite(kv); }
};

template <typename Scalar, typename... Tasks>
using TaskReferences = std::tuple<TaskReference<Scalar, Tasks::dim>...>;

template <typename Scalar, typename... Tasks>
using TaskGains = std::tuple<PositionGains<Scalar, Tasks::dim>...>;

template <typename Scalar, typename... Tasks>
bool references_finite(const TaskReferences<Scalar, Tasks...>& refs) {
  bool ok = true;
  std::apply([&](const auto&... r) { ((ok = ok && all_finite(r.position) && all_finite(r.velocity) &&
                                            all_finite(r.acceleration)), ...); },
             refs);
  return ok;
}

// A controller's torque limits before they are stated: not a number, so a
// Config that leaves them out makes every step latch fault_invalid_model.
template <typename Scalar, int N>
Vec<Scalar, N> unstated_limits() {
  return Vec<Scalar, N>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
}

// Latching fault logic and torque limits, shared by the controllers. The
// limits are required: each must be finite and positive, or every step
// latches fault_invalid_model with zero torque (no default limit).
template <typename Scalar, int N>
class SafetyGuard {
 public:
  explicit SafetyGuard(const Vec<Scalar, N>& torque_limit)
      : limit_(torque_limit), limits_stated_(all_finite(torque_limit) && (torque_limit.array() > Scalar(0)).all()) {}

  bool limits_stated() const { return limits_stated_; }

  bool faulted() const { return fault_ != StepStatus::ok; }
  StepStatus fault() const { return fault_; }
  void reset() { fault_ = StepStatus::ok; }
  const Vec<Scalar, N>& torque_limit() const { return limit_; }

  // Check inputs before the law runs. Returns false (and fills out) on a fault.
  template <typename Refs, typename RefsFinite>
  bool admit(const JointMeasurement<Scalar, N>& m, const Refs& refs, RefsFinite refs_finite,
             StepOutput<Scalar, N>& out) {
    if (!faulted()) {
      if (!limits_stated_) {
        fault_ = StepStatus::fault_invalid_model;
      } else if (!all_finite(m.q) || !all_finite(m.qd)) {
        fault_ = StepStatus::fault_invalid_measurement;
      } else if (!refs_finite(refs)) {
        fault_ = StepStatus::fault_invalid_reference;
      }
    }
    if (faulted()) {
      out.torque.setZero();
      out.status = fault_;
      return false;
    }
    return true;
  }

  // Latch a fault found inside the law (e.g. fault_invalid_model); zero torque.
  void trip(StepStatus fault, StepOutput<Scalar, N>& out) {
    fault_ = fault;
    out.torque.setZero();
    out.status = fault_;
  }

  // Check and clamp the law's result. Returns false on a fault.
  bool finish(const Vec<Scalar, N>& tau, bool singular, StepOutput<Scalar, N>& out,
              Scalar conditioning = Scalar(1)) {
    out.conditioning = conditioning;
    if (!all_finite(tau)) {
      fault_ = StepStatus::fault_non_finite_torque;
      out.torque.setZero();
      out.status = fault_;
      return false;
    }
    out.torque = tau.cwiseMin(limit_).cwiseMax(-limit_);
    if ((out.torque.array() != tau.array()).any()) {
      out.status = StepStatus::torque_saturated;
    } else {
      out.status = singular ? StepStatus::singular_task : StepStatus::ok;
    }
    return true;
  }

 private:
  Vec<Scalar, N> limit_;
  bool limits_stated_;
  StepStatus fault_ = StepStatus::ok;
};

// What every controller shares: its scalar and size, the per-task reference
// and gain tuples, and the safety guard (fault latch, torque limits). Each
// controller derives from it and defines its own step().
template <typename Model, typename... Tasks>
class ControllerBase {
 public:
  using Scalar = typename Model::ScalarType;
  static constexpr int N = Model::dof;
  using References = TaskReferences<Scalar, Tasks...>;
  using Gains = TaskGains<Scalar, Tasks...>;
  // Whether step() takes a StepInterval (the loop then says what happened
  // since the last step); the model-based laws keep no history.
  static constexpr bool kTakesStepInterval = false;

  void reset() { guard_.reset(); }
  bool faulted() const { return guard_.faulted(); }

 protected:
  explicit ControllerBase(const Vec<Scalar, N>& torque_limit) : guard_(torque_limit) {}

  // The inputs' check before the law runs; false (zero torque, fault latched) on a fault.
  bool admit(const JointMeasurement<Scalar, N>& m, const References& refs, StepOutput<Scalar, N>& out) {
    return guard_.admit(m, refs, references_finite<Scalar, Tasks...>, out);
  }

  // The model-based controllers' A_hat(q) and its inverse; false (zero torque,
  // fault_invalid_model latched) when the model's inertia is not positive definite.
  template <typename Kinematics>
  bool model_inertia(const Model& model, const Kinematics& kin, Mat<Scalar, N, N>& inertia,
                     Mat<Scalar, N, N>& inertia_inverse, StepOutput<Scalar, N>& out) {
    inertia = mass_matrix(model, kin);
    if (spd_inverse<Scalar, N>(inertia, inertia_inverse)) return true;
    guard_.trip(StepStatus::fault_invalid_model, out);
    return false;
  }

  SafetyGuard<Scalar, N> guard_;
};

}  // namespace osftde
