// Reference accelerations x-ddot*_i of the OSFTDE paper, section II.C.
#pragma once

#include <Eigen/Cholesky>

#include "osftde/types.hpp"

namespace osftde {

// Desired trajectory of one task, sampled at the control instant.
template <typename Scalar, int M>
struct TaskReference {
  Vec<Scalar, M> position = Vec<Scalar, M>::Zero();      // x_id
  Vec<Scalar, M> velocity = Vec<Scalar, M>::Zero();      // x-dot_id
  Vec<Scalar, M> acceleration = Vec<Scalar, M>::Zero();  // x-ddot_id
};

// Target impedance Lambda_id, B_id, K_id of eq. (19).
template <typename Scalar, int M>
struct TargetImpedance {
  Mat<Scalar, M, M> inertia = Mat<Scalar, M, M>::Identity();  // Lambda_id
  Mat<Scalar, M, M> damping = Mat<Scalar, M, M>::Zero();      // B_id
  Mat<Scalar, M, M> stiffness = Mat<Scalar, M, M>::Zero();    // K_id
};

// Diagonal position-control gains K_pi, K_vi of eq. (21).
template <typename Scalar, int M>
struct PositionGains {
  Vec<Scalar, M> kp = Vec<Scalar, M>::Zero();
  Vec<Scalar, M> kv = Vec<Scalar, M>::Zero();
};

// Impedance control, eq. (20):
//   x** = x-ddot_id + Lambda_id^-1 [B_id (x-dot_id - x-dot_i) + K_id (x_id - x_i) - F_ei]
// position_error = x_id - x_i (a task may wrap angles), velocity_error = x-dot_id - x-dot_i.
template <typename Scalar, int M>
Vec<Scalar, M> impedance_reference_acceleration(const TargetImpedance<Scalar, M>& z,
                                                const Vec<Scalar, M>& desired_acceleration,
                                                const Vec<Scalar, M>& velocity_error,
                                                const Vec<Scalar, M>& position_error,
                                                const Vec<Scalar, M>& interaction_force) {
  const Vec<Scalar, M> rhs = z.damping * velocity_error + z.stiffness * position_error - interaction_force;
  return desired_acceleration + z.inertia.ldlt().solve(rhs);
}

// Position control, eq. (21): x** = x-ddot_id + K_vi (x-dot_id - x-dot_i) + K_pi (x_id - x_i).
template <typename Scalar, int M>
Vec<Scalar, M> position_reference_acceleration(const PositionGains<Scalar, M>& g,
                                               const Vec<Scalar, M>& desired_acceleration,
                                               const Vec<Scalar, M>& velocity_error,
                                               const Vec<Scalar, M>& position_error) {
  return desired_acceleration + g.kv.cwiseProduct(velocity_error) + g.kp.cwiseProduct(position_error);
}

// Eq. (22): K_vi = Lambda_id^-1 B_id, K_pi = Lambda_id^-1 K_id (full matrices).
template <typename Scalar, int M>
void position_gains_from_impedance(const TargetImpedance<Scalar, M>& z, Mat<Scalar, M, M>& kv,
                                   Mat<Scalar, M, M>& kp) {
  const auto ldlt = z.inertia.ldlt();
  kv = ldlt.solve(z.damping);
  kp = ldlt.solve(z.stiffness);
}

// Implicit force control, eqs. (24)-(25):
//   x** = x-ddot_id + K_vfi (x-dot_id - x-dot_i) + K_pfi (F_eid - F_ei),
//   K_vfi = Lambda_id^-1 B_id, K_pfi = Lambda_id^-1.
template <typename Scalar, int M>
Vec<Scalar, M> implicit_force_reference_acceleration(const TargetImpedance<Scalar, M>& z,
                                                     const Vec<Scalar, M>& desired_acceleration,
                                                     const Vec<Scalar, M>& velocity_error,
                                                     const Vec<Scalar, M>& desired_interaction_force,
                                                     const Vec<Scalar, M>& interaction_force) {
  const Vec<Scalar, M> rhs = z.damping * velocity_error + (desired_interaction_force - interaction_force);
  return desired_acceleration + z.inertia.ldlt().solve(rhs);
}

}  // namespace osftde
