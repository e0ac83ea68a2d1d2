// The model-based OSF law of core/include/osftde/controllers/osf.hpp, written a
// second time, deliberately, the way a user of a general-purpose dynamics
// library would write it: on DART (Debian's libdart-dev), with dynamic-size
// Eigen (Eigen::MatrixXd / VectorXd) like DART's own operational-space
// examples. This is the comparison the benchmark issue asks for: the same law
// with the dynamics from DART instead of our fixed-size kernels, so the
// osf_dart rows show what the fixed-size kernels buy. It is not used by any
// controller; it exists for bench_cycle only.
//
// Per step: Skeleton::setPositions / setVelocities, then from DART
//   A^-1       Skeleton::getInvMassMatrix()           (DART's own, articulated-body)
//   b + g      Skeleton::getCoriolisAndGravityForces() (the torque that holds the
//                                                       motion at q-ddot = 0, as ours)
//   J_i        EndEffector::getLinearJacobian() / getAngularJacobian()   (world)
//   J-dot_i q-dot  getLinearJacobianDeriv() / getAngularJacobianDeriv() (classic, world) times q-dot
//   x_i        EndEffector::getWorldTransform()
//   A          Skeleton::getMassMatrix() (only with the null-space posture)
// and then, per level i in priority order (what it mirrors of osf.hpp and
// task_hierarchy.hpp, term by term):
//   J_i|prev  = J_i N_prev(i)                                   (TaskHierarchy::update_level)
//   Lambda_i  = (J_i|prev A^-1 J_i|prev^T)^-1, by the rule of linalg.hpp's
//               spd_inverse_or_pseudo_inverse (Cholesky when its pivots pass the same
//               test against the same reference scale |J_i|^2 max diag A^-1, else the
//               eigen-decomposition with the same cut-off), rewritten for MatrixXd
//   Jbar_i    = A^-1 J_i|prev^T Lambda_i                         (14)
//   N_prev(i+1) = N_prev(i) - Jbar_i J_i|prev                    (8)
//   e_i, e-dot_i: the error definitions of spatial_tasks.hpp, from DART's pose:
//               position x_d - x; orientation log(R_d R^T) as a rotation vector
//               (Eigen::AngleAxis, the same formula as ToolOrientationTask::error,
//               with R straight from DART and R_d kept as a matrix);
//               e-dot = x-dot_d - J_i q-dot
//   x*_i      = x-ddot_d + K_v e-dot + K_p e                      (21)
//   a_i       = x*_i - J-dot_i q-dot - J_i q-ddot_prev(i)
//   F_i       = Lambda_i a_i + Jbar_i^T (b + g)                  (35)-(36)
//   tau      += J_i|prev^T F_i                                   (34)
//   q-ddot_prev(i+1) = q-ddot_prev(i) + Jbar_i a_i
// then, with the posture behaviour (NullSpacePosture in osf.hpp):
//   tau += N_prev(k+1)^T [A (K_P0 (q_rest - q) - K_D0 q-dot) + b + g]
// and the safety reaction of controller_common.hpp's SafetyGuard, reduced to
// what a step needs here: a non-finite measurement or torque gives zero torque
// (not latched), a finite torque is clamped to +/- torque_limit. The
// references are fixed at construction and not re-checked per step.
// What differs from osf.hpp on purpose: dynamic sizes (heap temporaries), the
// dynamics from DART, R_d held as a matrix (ours converts the rotation-vector
// reference every step), no latching fault state.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "dart_panda.hpp"

namespace bench {

class DartOsfController {
 public:
  enum class TaskType { tool_position, tool_orientation };
  struct Task {
    TaskType type = TaskType::tool_position;
    Eigen::Vector3d kp = Eigen::Vector3d::Zero();  // K_p [1/s^2]
    Eigen::Vector3d kv = Eigen::Vector3d::Zero();  // K_v [1/s]
    Eigen::Vector3d position = Eigen::Vector3d::Zero();        // x_d (tool_position)
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();    // R_d (tool_orientation)
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();        // x-dot_d (linear or angular)
    Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();    // x-ddot_d
  };
  struct Posture {
    bool enabled = false;
    Eigen::VectorXd rest, kp, kv;  // q_rest, K_P0, K_D0
  };
  struct Config {
    std::vector<Task> tasks;  // in priority order
    Posture posture;
    Eigen::VectorXd torque_limit;
  };

  DartOsfController(DartPanda robot, Config config);

  // One control step; returns the commanded torque (valid until the next call).
  const Eigen::VectorXd& step(const Eigen::VectorXd& q, const Eigen::VectorXd& dq);
  // Steps since construction in which a task lost rank (eigen-decomposition path).
  std::size_t singular_steps() const { return singular_steps_; }

 private:
  DartPanda robot_;
  Config config_;
  Eigen::VectorXd tau_;
  std::size_t singular_steps_ = 0;
};

}  // namespace bench
