// What a controller step reads and returns, as the HAL exchanges it with the
// drives: joint measurements, the commanded torque and the step's status. A
// light header (Eigen's core only), so hal/ need not see any task or model type.
#pragma once

#include <cstdint>

#include "osftde/types.hpp"

namespace osftde {

// Joint state as a drive measures it: positions and velocities, sampled.
template <typename Scalar, int N>
struct JointMeasurement {
  Vec<Scalar, N> q = Vec<Scalar, N>::Zero();
  Vec<Scalar, N> qd = Vec<Scalar, N>::Zero();
};

// A six-axis force/torque sensor's reading, for the controllers that take a
// contact force (impedance and hybrid control). The interaction wrench in the
// papers' sense: the force F_e (OSFTDE paper, eq. 19) = F_C (Gauss paper,
// eq. 34) that the tool exerts ON the environment [N], and its moment [N m]
// about the sensor's origin, both in the sensor's frame (a flange-mounted
// sensor: the flange frame). A controller rotates it into the base frame and
// refers it to its task point with its own model. `valid` false: no reading
// this cycle; a controller that needs one does not use a stale one.
template <typename Scalar>
struct WrenchMeasurement {
  Vec<Scalar, 3> force = Vec<Scalar, 3>::Zero();
  Vec<Scalar, 3> moment = Vec<Scalar, 3>::Zero();
  bool valid = false;
};

enum class StepStatus : std::uint8_t {
  ok = 0,
  torque_saturated,           // at least one joint clamped to its limit
  singular_task,              // a task lost rank; its force along the lost direction is zero
  fault_invalid_measurement,  // NaN/inf in q or q-dot: zero torque, latched
  fault_invalid_reference,    // NaN/inf in a task reference: zero torque, latched
  fault_non_finite_torque,    // the law produced NaN/inf: zero torque, latched
  fault_invalid_model,        // the controller's model inertia is not positive definite: zero torque, latched
};

inline bool is_fault(StepStatus s) {
  return s == StepStatus::fault_invalid_measurement || s == StepStatus::fault_invalid_reference ||
         s == StepStatus::fault_non_finite_torque || s == StepStatus::fault_invalid_model;
}

inline const char* to_string(StepStatus s) {
  switch (s) {
    case StepStatus::ok: return "ok";
    case StepStatus::torque_saturated: return "torque_saturated";
    case StepStatus::singular_task: return "singular_task";
    case StepStatus::fault_invalid_measurement: return "fault_invalid_measurement";
    case StepStatus::fault_invalid_reference: return "fault_invalid_reference";
    case StepStatus::fault_non_finite_torque: return "fault_non_finite_torque";
    case StepStatus::fault_invalid_model: return "fault_invalid_model";
  }
  return "unknown";
}

// The time-delay estimate's timing contract: what happened between the
// previous step's sample and this one, as the loop knows it. `periods`: how
// many control periods L apart the two samples are (1 normally; more after
// missed samples or an overrun's skipped ticks). `applied_torque`: the mean
// torque the drives applied over that interval, i.e. what was written (after
// the controller's clamp), zero in cycles without a sample, the held command
// through skipped ticks. Controllers that estimate from the past
// (OsftdeController) take it; the model-based ones need no history.
template <typename Scalar, int N>
struct StepInterval {
  int periods = 1;
  Vec<Scalar, N> applied_torque = Vec<Scalar, N>::Zero();
};

template <typename Scalar, int N>
struct StepOutput {
  Vec<Scalar, N> torque = Vec<Scalar, N>::Zero();  // Gamma, to be applied from now to the next step
  StepStatus status = StepStatus::ok;
  // Telemetry: how close the step's tasks are to a singular posture, the
  // smallest over the tasks of (a lower bound of) the smallest eigenvalue of
  // the inverse task inertia J A^-1 J^T over its trace (linalg.hpp
  // damped_task_inertia); for the Gauss controllers the same figure of the
  // matrix their metric's law pseudo-inverts (J, J M^-1 J^T, J M^-1,
  // J M^-1 S: damped_gram_inverse). Dimensionless, 1 when the controller
  // does not report it; the inversion damps below 1e-6, 0 at rank loss.
  Scalar conditioning = Scalar(1);
};

}  // namespace osftde
