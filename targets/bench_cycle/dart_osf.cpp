// See dart_osf.hpp: osf.hpp's law, a second time, on DART and dynamic-size Eigen.
#include "dart_osf.hpp"

#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace bench {

namespace {

// linalg.hpp's spd_inverse_or_pseudo_inverse for a dynamic-size matrix (same
// threshold sqrt(eps), same fast-path test, same fallback). Returns the number
// of dropped directions.
int spd_inverse_or_pseudo_inverse(const Eigen::MatrixXd& a, Eigen::MatrixXd& a_inv, double reference_scale) {
  const double relative_threshold = std::sqrt(std::numeric_limits<double>::epsilon());
  const double cutoff = relative_threshold * reference_scale;
  const Eigen::Index m = a.rows();
  const double scale = a.diagonal().cwiseAbs().maxCoeff();
  if (!(scale > cutoff)) {
    a_inv.setZero(m, m);
    return int(m);
  }
  Eigen::LLT<Eigen::MatrixXd> llt(a);
  if (llt.info() == Eigen::Success) {
    const Eigen::VectorXd d = llt.matrixLLT().diagonal();
    const double min_pivot = d.minCoeff();
    const double max_pivot = d.maxCoeff();
    if (min_pivot * min_pivot > cutoff && min_pivot * min_pivot > relative_threshold * max_pivot * max_pivot) {
      a_inv.setIdentity(m, m);
      llt.solveInPlace(a_inv);
      return 0;
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  Eigen::VectorXd inv_lambda(m);
  int dropped = 0;
  for (Eigen::Index i = 0; i < m; ++i) {
    if (lambda(i) > cutoff) {
      inv_lambda(i) = 1.0 / lambda(i);
    } else {
      inv_lambda(i) = 0.0;
      ++dropped;
    }
  }
  a_inv = eig.eigenvectors() * inv_lambda.asDiagonal() * eig.eigenvectors().transpose();
  return dropped;
}

}  // namespace

DartOsfController::DartOsfController(DartPanda robot, Config config)
    : robot_(std::move(robot)), config_(std::move(config)), tau_(Eigen::VectorXd::Zero(robot_.skeleton->getNumDofs())) {}

const Eigen::VectorXd& DartOsfController::step(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  const Eigen::Index n = q.size();
  if (!q.allFinite() || !dq.allFinite()) {
    tau_.setZero(n);
    return tau_;
  }
  dart::dynamics::Skeleton& skel = *robot_.skeleton;
  const dart::dynamics::EndEffector& tool = *robot_.tool;
  skel.setPositions(q);
  skel.setVelocities(dq);

  const Eigen::MatrixXd& inertia_inverse = skel.getInvMassMatrix();  // A^-1
  const Eigen::VectorXd& nonlinear = skel.getCoriolisAndGravityForces();  // b + g
  const Eigen::Isometry3d& pose = tool.getWorldTransform();

  Eigen::MatrixXd null_space = Eigen::MatrixXd::Identity(n, n);  // N_prev(i)
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd higher_priority_acceleration = Eigen::VectorXd::Zero(n);
  bool singular = false;
  for (const Task& task : config_.tasks) {
    Eigen::MatrixXd jacobian;
    Eigen::VectorXd jdot_qdot;
    Eigen::Vector3d error;
    if (task.type == TaskType::tool_position) {
      jacobian = tool.getLinearJacobian();
      jdot_qdot = tool.getLinearJacobianDeriv() * dq;
      error = task.position - pose.translation();
    } else {
      jacobian = tool.getAngularJacobian();
      jdot_qdot = tool.getAngularJacobianDeriv() * dq;
      const Eigen::AngleAxisd log(Eigen::Matrix3d(task.rotation * pose.linear().transpose()));  // log(R_d R^T)
      error = log.angle() * log.axis();
    }
    const Eigen::VectorXd velocity_error = task.velocity - jacobian * dq;
    const Eigen::VectorXd x_star =
        task.acceleration + task.kv.cwiseProduct(velocity_error) + task.kp.cwiseProduct(error);  // (21)

    const Eigen::MatrixXd projected = jacobian * null_space;  // J_i|prev(i)
    const Eigen::MatrixXd ainv_jt = inertia_inverse * projected.transpose();
    const Eigen::MatrixXd lambda_inverse = projected * ainv_jt;
    const double reference = jacobian.rowwise().squaredNorm().maxCoeff() * inertia_inverse.diagonal().maxCoeff();
    Eigen::MatrixXd task_inertia;  // Lambda_i|prev(i)
    if (spd_inverse_or_pseudo_inverse(lambda_inverse, task_inertia, reference) > 0) singular = true;
    const Eigen::MatrixXd jbar = ainv_jt * task_inertia;  // J_i|prev(i)^{A+}

    const Eigen::VectorXd a = x_star - jdot_qdot - jacobian * higher_priority_acceleration;
    const Eigen::VectorXd force = task_inertia * a + jbar.transpose() * nonlinear;  // (35)-(36)
    tau += projected.transpose() * force;                                          // (34)
    higher_priority_acceleration += jbar * a;
    null_space -= jbar * projected;  // (8)
  }
  if (config_.posture.enabled) {
    const Eigen::VectorXd acceleration =
        config_.posture.kp.cwiseProduct(config_.posture.rest - q) - config_.posture.kv.cwiseProduct(dq);
    tau += null_space.transpose() * (skel.getMassMatrix() * acceleration + nonlinear);
  }
  if (singular) ++singular_steps_;
  if (!tau.allFinite()) {
    tau_.setZero(n);
    return tau_;
  }
  tau_ = tau.cwiseMin(config_.torque_limit).cwiseMax(-config_.torque_limit);
  return tau_;
}

}  // namespace bench
