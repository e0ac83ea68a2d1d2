// The Gauss-principle control laws of Peters, Mistry, Udwadia, Cory,
// Nakanishi, Schaal, "A Unifying Methodology for the Control of Robotic
// Systems" (IROS 2005): the general law of Theorem 1 with the joint-space
// command of Theorem 3, and the closed forms the paper derives from it.
//
// Notation as in the paper: M(q) q-ddot = u + F, F = -(C + G) (eq. 1); a task
// A q-ddot = b (eq. 3); a metric N (cost u^T N u, eq. 4), used through
// N^-1/2. `c_plus_g` is C + G = -F. All sizes are fixed at compile time; no
// function here allocates, throws or blocks.
//
// Two sign slips of the paper are not copied: eq. (17) and eq. (23) print
// "- K_P (q_d - q)" where eq. (15) gives "+ K_P (q_d - q)" (eq. 18 has +), and
// eqs. (36)/(38) print b = F_C - M_d x-ddot_d - ..., where eq. (35) gives
// b = M_d x-ddot_d + D_d (x-dot_d - J q-dot) + P_d (x_d - f(q)) - F_C - M_d J-dot q-dot.
// The code follows (15) and (35); the tests check the closed forms against the
// general law, and the general law against a direct solution of the
// constrained least-squares problem.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "osftde/linalg.hpp"
#include "osftde/types.hpp"

namespace osftde {

// The metrics the paper names (Sec. III-B): M^-2 (eq. 31), M^-1 (eq. 32),
// I (eq. 33) and diag(1/tau_max) (end of Sec. III-B3).
enum class GaussMetric : unsigned char { inverse_inertia_squared, inverse_inertia, identity, inverse_torque_limit };

inline const char* to_string(GaussMetric m) {
  switch (m) {
    case GaussMetric::inverse_inertia_squared: return "M^-2";
    case GaussMetric::inverse_inertia: return "M^-1";
    case GaussMetric::identity: return "I";
    case GaussMetric::inverse_torque_limit: return "diag(1/tau_max)";
  }
  return "unknown";
}

// N^-1/2 of a metric: M for M^-2, M^1/2 for M^-1 (symmetric square root by
// eigen-decomposition), I, diag(sqrt(tau_max)).
template <typename Scalar, int N>
Mat<Scalar, N, N> metric_inverse_sqrt(GaussMetric metric, const Mat<Scalar, N, N>& inertia,
                                      const Vec<Scalar, N>& torque_limit) {
  switch (metric) {
    case GaussMetric::inverse_inertia_squared: return inertia;
    case GaussMetric::inverse_inertia: {
      Eigen::SelfAdjointEigenSolver<Mat<Scalar, N, N>> eig(inertia);
      return eig.operatorSqrt();
    }
    case GaussMetric::identity: return Mat<Scalar, N, N>::Identity();
    case GaussMetric::inverse_torque_limit: return torque_limit.cwiseSqrt().asDiagonal();
  }
  return Mat<Scalar, N, N>::Identity();
}

// Theorem 1 with a joint-space command u1 (Theorem 3, eq. 12), for an
// actuation matrix D (n x p, M q-ddot = D u + F; D = I for a fully actuated
// arm, a muscle matrix for an overactuated one, eqs. 20-21):
//   u = u1 + N^-1/2 (A M^-1 D N^-1/2)^+ (b - A M^-1 (F + D u1))        (6), (12)
// The pseudo-inverse is damped_pseudo_inverse (linalg.hpp). Returns the number
// of damped directions (0 away from singular tasks).
template <typename Scalar, int N, int K, int P>
int gauss_control_law_actuated(const Mat<Scalar, K, N>& a, const Vec<Scalar, K>& b,
                               const Mat<Scalar, N, N>& inertia_inverse, const Vec<Scalar, N>& f,
                               const Mat<Scalar, N, P>& actuation, const Mat<Scalar, P, P>& metric_inverse_sqrt,
                               const Vec<Scalar, P>& u1, Vec<Scalar, P>& u,
                               const PseudoInverseSettings<Scalar>& pinv = PseudoInverseSettings<Scalar>()) {
  const Mat<Scalar, K, N> a_minv = a * inertia_inverse;
  const Mat<Scalar, K, P> d = a_minv * actuation * metric_inverse_sqrt;  // A M^-1 D N^-1/2
  Mat<Scalar, P, K> d_pinv;
  const int damped = damped_pseudo_inverse<Scalar, K, P>(d, d_pinv, pinv);
  const Vec<Scalar, N> total_force = f + actuation * u1;  // F + D u1
  const Vec<Scalar, K> residual = b - a_minv * total_force;
  u = u1 + metric_inverse_sqrt * (d_pinv * residual);
  return damped;
}

// Fully actuated (D = I): u = u1 + N^-1/2 (A M^-1 N^-1/2)^+ (b - A M^-1 (F + u1))   (6), (12)
template <typename Scalar, int N, int K>
int gauss_control_law(const Mat<Scalar, K, N>& a, const Vec<Scalar, K>& b, const Mat<Scalar, N, N>& inertia_inverse,
                      const Vec<Scalar, N>& f, const Mat<Scalar, N, N>& metric_inverse_sqrt, const Vec<Scalar, N>& u1,
                      Vec<Scalar, N>& u, const PseudoInverseSettings<Scalar>& pinv = PseudoInverseSettings<Scalar>()) {
  return gauss_control_law_actuated<Scalar, N, K, N>(a, b, inertia_inverse, f, Mat<Scalar, N, N>::Identity(),
                                                     metric_inverse_sqrt, u1, u, pinv);
}

// ---------------------------------------------------------------------------
// Task descriptions A q-ddot = b.

// Joint-space trajectory attractor, eqs. (15)-(17) (sign of (15)):
//   A = I, b = q-ddot_d + K_D (q-dot_d - q-dot) + K_P (q_d - q)
template <typename Scalar, int N>
Vec<Scalar, N> joint_task_acceleration(const Vec<Scalar, N>& q_d, const Vec<Scalar, N>& qd_d,
                                       const Vec<Scalar, N>& qdd_d, const Vec<Scalar, N>& q,
                                       const Vec<Scalar, N>& qd, const Vec<Scalar, N>& kp, const Vec<Scalar, N>& kd) {
  return qdd_d + kd.cwiseProduct(qd_d - qd) + kp.cwiseProduct(q_d - q);  // (17)
}

// End-effector attractor, eq. (30): A = J, b = x-ddot_d + K_D (x-dot_d - x-dot) + K_P (x_d - x) - J-dot q-dot.
// `reference_acceleration` is x-ddot_d + K_D (..) + K_P (..) (reference.hpp, eq. 21 of the OSFTDE paper).
template <typename Scalar, int K>
Vec<Scalar, K> end_effector_task_b(const Vec<Scalar, K>& reference_acceleration, const Vec<Scalar, K>& jdot_qdot) {
  return reference_acceleration - jdot_qdot;  // (30)
}

// Impedance task, eqs. (35)-(38) (signs of (35)): A = M_d J,
//   b = M_d x-ddot_d + D_d (x-dot_d - J q-dot) + P_d (x_d - f(q)) - F_C - M_d J-dot q-dot.
template <typename Scalar, int K>
Vec<Scalar, K> impedance_task_b(const Mat<Scalar, K, K>& desired_inertia, const Mat<Scalar, K, K>& desired_damping,
                                const Mat<Scalar, K, K>& desired_stiffness, const Vec<Scalar, K>& contact_force,
                                const Vec<Scalar, K>& x_d, const Vec<Scalar, K>& xd_d, const Vec<Scalar, K>& xdd_d,
                                const Vec<Scalar, K>& x, const Vec<Scalar, K>& xd, const Vec<Scalar, K>& jdot_qdot) {
  return desired_inertia * (xdd_d - jdot_qdot) + desired_damping * (xd_d - xd) + desired_stiffness * (x_d - x) -
         contact_force;  // (38)
}

// Null-space posture stabilisation of the paper's evaluation (Sec. IV):
//   u0 = M (K_P0 (q_rest - q) - K_D0 q-dot)
template <typename Scalar, int N>
Vec<Scalar, N> null_space_posture_command(const Mat<Scalar, N, N>& inertia, const Vec<Scalar, N>& q_rest,
                                          const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd,
                                          const Vec<Scalar, N>& kp0, const Vec<Scalar, N>& kd0) {
  return inertia * (kp0.cwiseProduct(q_rest - q) - kd0.cwiseProduct(qd));
}

// ---------------------------------------------------------------------------
// Closed forms: each equals gauss_control_law for its metric and u1 (tested).

// Inverse dynamics control law, eq. (18): u = M b + C + G (any metric, any u1).
template <typename Scalar, int N>
Vec<Scalar, N> inverse_dynamics_control_law(const Mat<Scalar, N, N>& inertia, const Vec<Scalar, N>& c_plus_g,
                                            const Vec<Scalar, N>& b) {
  return inertia * b + c_plus_g;  // (18)
}

// Overactuated arm, eqs. (22)-(24), D u = M q-ddot + C + G with p > n actuators
// and N = I: u = D^+ M b + D^+ (C + G). D is constant: pass D^+ (computed once,
// e.g. with damped_pseudo_inverse).
template <typename Scalar, int N, int P>
Vec<Scalar, P> overactuated_inverse_dynamics_control_law(const Mat<Scalar, P, N>& actuation_pinv,
                                                         const Mat<Scalar, N, N>& inertia,
                                                         const Vec<Scalar, N>& c_plus_g, const Vec<Scalar, N>& b) {
  return actuation_pinv * (inertia * b + c_plus_g);  // (23)-(24)
}

// Resolved-acceleration kinematic control, N = M^-2, u1 = u0 + C + G, eq. (31):
//   u = M J^+ b + M (I - J^+ J) M^-1 u0 + C + G
// evaluated as M (J^+ (b - J z) + z) + C + G with z = M^-1 u0.
template <typename Scalar, int N, int K>
int resolved_acceleration_control_law(const Mat<Scalar, N, N>& inertia, const Mat<Scalar, N, N>& inertia_inverse,
                                      const Mat<Scalar, K, N>& jacobian, const Vec<Scalar, K>& b,
                                      const Vec<Scalar, N>& u0, const Vec<Scalar, N>& c_plus_g, Vec<Scalar, N>& u,
                                      const PseudoInverseSettings<Scalar>& pinv = PseudoInverseSettings<Scalar>(),
                                      Scalar* conditioning = nullptr) {
  Mat<Scalar, N, K> j_pinv;
  const int damped = damped_pseudo_inverse<Scalar, K, N>(jacobian, j_pinv, pinv, conditioning);
  const Vec<Scalar, N> z = inertia_inverse * u0;
  const Vec<Scalar, N> joint_acceleration = j_pinv * (b - jacobian * z) + z;
  u = inertia * joint_acceleration + c_plus_g;  // (31)
  return damped;
}

// Khatib's operational-space control, N = M^-1, u1 = u0 + C + G, eq. (32):
//   u = J^T (J M^-1 J^T)^-1 b + C + G + (I - J^T (J M^-1 J^T)^-1 J M^-1) u0
// (the paper writes the last term M (I - M^-1 J^T Lambda J) M^-1 u0, the same).
// Lambda = (J M^-1 J^T)^# by damped_gram_inverse: J M^-1 J^T is the Gram
// matrix of J M^-1/2, so this is the general law's damped pseudo-inverse.
template <typename Scalar, int N, int K>
int operational_space_control_law(const Mat<Scalar, N, N>& inertia_inverse, const Mat<Scalar, K, N>& jacobian,
                                  const Vec<Scalar, K>& b, const Vec<Scalar, N>& u0, const Vec<Scalar, N>& c_plus_g,
                                  Vec<Scalar, N>& u,
                                  const PseudoInverseSettings<Scalar>& pinv = PseudoInverseSettings<Scalar>(),
                                  Scalar* conditioning = nullptr) {
  const Mat<Scalar, N, K> minv_jt = inertia_inverse * jacobian.transpose();
  Mat<Scalar, K, K> lambda;
  const int dropped = damped_gram_inverse<Scalar, K>(jacobian * minv_jt, lambda, pinv, conditioning);
  const Vec<Scalar, K> force = lambda * (b - minv_jt.transpose() * u0);  // Lambda (b - J M^-1 u0)
  u = jacobian.transpose() * force + u0 + c_plus_g;                     // (32)
  return dropped;
}

// Identity metric, N = I, eq. (33), for any u1:
//   u = (J M^-1)^+ (b + J M^-1 (C + G)) + (I - (J M^-1)^+ J M^-1) u1
// evaluated as u1 + (J M^-1)^+ (b + J M^-1 (C + G - u1)).
template <typename Scalar, int N, int K>
int identity_metric_control_law(const Mat<Scalar, N, N>& inertia_inverse, const Mat<Scalar, K, N>& jacobian,
                                const Vec<Scalar, K>& b, const Vec<Scalar, N>& u1, const Vec<Scalar, N>& c_plus_g,
                                Vec<Scalar, N>& u,
                                const PseudoInverseSettings<Scalar>& pinv = PseudoInverseSettings<Scalar>(),
                                Scalar* conditioning = nullptr) {
  const Mat<Scalar, K, N> j_minv = jacobian * inertia_inverse;
  Mat<Scalar, N, K> j_minv_pinv;
  const int damped = damped_pseudo_inverse<Scalar, K, N>(j_minv, j_minv_pinv, pinv, conditioning);
  u = u1 + j_minv_pinv * (b + j_minv * (c_plus_g - u1));  // (33)
  return damped;
}

// Torque-limit metric N = diag(1/tau_max) (Sec. III-B3), for any u1, with
// S = N^-1/2 = diag(sqrt(tau_max)):
//   u = u1 + S (J M^-1 S)^+ (b + J M^-1 (C + G - u1))
template <typename Scalar, int N, int K>
int torque_limit_metric_control_law(const Mat<Scalar, N, N>& inertia_inverse, const Mat<Scalar, K, N>& jacobian,
                                    const Vec<Scalar, K>& b, const Vec<Scalar, N>& u1,
                                    const Vec<Scalar, N>& c_plus_g, const Vec<Scalar, N>& torque_limit,
                                    Vec<Scalar, N>& u,
                                    const PseudoInverseSettings<Scalar>& pinv = PseudoInverseSettings<Scalar>(),
                                    Scalar* conditioning = nullptr) {
  const Vec<Scalar, N> s = torque_limit.cwiseSqrt();
  const Mat<Scalar, K, N> j_minv = jacobian * inertia_inverse;
  const Mat<Scalar, K, N> weighted = j_minv * s.asDiagonal();
  Mat<Scalar, N, K> weighted_pinv;
  const int damped = damped_pseudo_inverse<Scalar, K, N>(weighted, weighted_pinv, pinv, conditioning);
  u = u1 + s.asDiagonal() * (weighted_pinv * (b + j_minv * (c_plus_g - u1)));
  return damped;
}

// Impedance control with N = M^-2, u1 = C + G + u0, eqs. (39)-(40), using
// (M_d J)^+ = J^+ M_d^-1 (M_d invertible, J of full row rank):
//   u = M J^+ M_d^-1 b_imp + M (I - J^+ J) M^-1 u0 + C + G, b_imp from (38).
template <typename Scalar, int N, int K>
int impedance_control_law_kinematic(const Mat<Scalar, N, N>& inertia, const Mat<Scalar, N, N>& inertia_inverse,
                                    const Mat<Scalar, K, N>& jacobian, const Mat<Scalar, K, K>& desired_inertia,
                                    const Vec<Scalar, K>& b_impedance, const Vec<Scalar, N>& u0,
                                    const Vec<Scalar, N>& c_plus_g, Vec<Scalar, N>& u,
                                    const PseudoInverseSettings<Scalar>& pinv = PseudoInverseSettings<Scalar>()) {
  const Vec<Scalar, K> task_acceleration = desired_inertia.ldlt().solve(b_impedance);  // M_d^-1 b
  return resolved_acceleration_control_law<Scalar, N, K>(inertia, inertia_inverse, jacobian, task_acceleration, u0,
                                                         c_plus_g, u, pinv);  // (40)
}

// Impedance control with N = M^-1, u1 = C + G + u0, eqs. (41)-(42):
//   u = J^T (J M^-1 J^T)^-1 M_d^-1 b_imp + C + G + (I - J^T (J M^-1 J^T)^-1 J M^-1) u0.
template <typename Scalar, int N, int K>
int impedance_control_law_dynamically_consistent(const Mat<Scalar, N, N>& inertia_inverse,
                                                 const Mat<Scalar, K, N>& jacobian,
                                                 const Mat<Scalar, K, K>& desired_inertia,
                                                 const Vec<Scalar, K>& b_impedance, const Vec<Scalar, N>& u0,
                                                 const Vec<Scalar, N>& c_plus_g, Vec<Scalar, N>& u,
                                                 const PseudoInverseSettings<Scalar>& pinv =
                                                     PseudoInverseSettings<Scalar>()) {
  const Vec<Scalar, K> task_acceleration = desired_inertia.ldlt().solve(b_impedance);  // M_d^-1 b
  return operational_space_control_law<Scalar, N, K>(inertia_inverse, jacobian, task_acceleration, u0, c_plus_g, u,
                                                     pinv);  // (42)
}

// Hybrid position/force control, eqs. (43)-(46): a constraint A_phi q-ddot = b_phi
// (for phi(q) = 0: A_phi = J_phi, b_phi = -J-dot_phi q-dot) and the joint-space
// command u1 = C + G + J_phi^T F_d (44) give, for a metric with S = N^-1/2,
//   u = C + G + S X^+ b_phi + S (I - X^+ X) S^-1 J_phi^T F_d,  X = A_phi M^-1 S   (46)
// (the paper's (46) prints A for A_phi in the projector).
template <typename Scalar, int N, int K>
int hybrid_control_law(const Mat<Scalar, N, N>& inertia_inverse, const Mat<Scalar, N, N>& metric_inverse_sqrt,
                       const Mat<Scalar, K, N>& constraint_jacobian, const Vec<Scalar, K>& b_constraint,
                       const Vec<Scalar, K>& desired_force, const Vec<Scalar, N>& c_plus_g, Vec<Scalar, N>& u,
                       const PseudoInverseSettings<Scalar>& pinv = PseudoInverseSettings<Scalar>()) {
  const Mat<Scalar, K, N> x = constraint_jacobian * inertia_inverse * metric_inverse_sqrt;
  Mat<Scalar, N, K> x_pinv;
  const int damped = damped_pseudo_inverse<Scalar, K, N>(x, x_pinv, pinv);
  // S^-1 J_phi^T F_d, by a Cholesky solve (S is symmetric positive definite).
  const Vec<Scalar, N> scaled_force = metric_inverse_sqrt.llt().solve(constraint_jacobian.transpose() * desired_force);
  const Vec<Scalar, N> null_space_force = scaled_force - x_pinv * (x * scaled_force);  // (I - X^+ X) S^-1 J^T F_d
  u = c_plus_g + metric_inverse_sqrt * (x_pinv * b_constraint + null_space_force);   // (46)
  return damped;
}

}  // namespace osftde
