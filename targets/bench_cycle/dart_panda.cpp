#include "dart_panda.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <dart/dynamics/BodyNode.hpp>
#include <dart/dynamics/Inertia.hpp>
#include <dart/dynamics/PrismaticJoint.hpp>
#include <dart/dynamics/RevoluteJoint.hpp>

namespace bench {

DartPanda make_dart_panda(const osftde::SpatialChain<double, 7>& model) {
  using namespace dart::dynamics;
  DartPanda out;
  out.skeleton = Skeleton::create("panda");
  BodyNode* parent = nullptr;
  for (int i = 0; i < 7; ++i) {
    Eigen::Isometry3d parent_to_joint = Eigen::Isometry3d::Identity();
    parent_to_joint.linear() = model.tree_rotation[std::size_t(i)];
    parent_to_joint.translation() = model.tree_translation[std::size_t(i)];
    BodyNode::Properties body;
    body.mName = "link" + std::to_string(i + 1);
    body.mInertia = Inertia(model.mass[std::size_t(i)], model.com[std::size_t(i)], model.inertia[std::size_t(i)]);
    const std::string joint_name = "joint" + std::to_string(i + 1);
    BodyNode* bn = nullptr;
    if (model.type[std::size_t(i)] == osftde::JointType::revolute) {
      RevoluteJoint::Properties joint;
      joint.mName = joint_name;
      joint.mT_ParentBodyToJoint = parent_to_joint;
      joint.mT_ChildBodyToJoint = Eigen::Isometry3d::Identity();
      joint.mAxis = model.axis[std::size_t(i)];
      bn = out.skeleton->createJointAndBodyNodePair<RevoluteJoint>(parent, joint, body).second;
    } else {
      PrismaticJoint::Properties joint;
      joint.mName = joint_name;
      joint.mT_ParentBodyToJoint = parent_to_joint;
      joint.mT_ChildBodyToJoint = Eigen::Isometry3d::Identity();
      joint.mAxis = model.axis[std::size_t(i)];
      bn = out.skeleton->createJointAndBodyNodePair<PrismaticJoint>(parent, joint, body).second;
    }
    parent = bn;
  }
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.linear() = model.tool_rotation;
  tool.translation() = model.tool_translation;
  out.tool = parent->createEndEffector("tool");
  out.tool->setDefaultRelativeTransform(tool, /*useNow=*/true);
  out.skeleton->setGravity(model.gravity);
  return out;
}

double DartModelCheck::max() const {
  return std::max({mass_matrix, nonlinear, tool_pose, tool_jacobian, tool_jdot_qdot});
}

std::string DartModelCheck::summary() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "DART model of the Panda vs osftde::models::panda at %d postures: max relative difference "
                "mass matrix %.1e, C+g %.1e, tool pose %.1e, tool Jacobian %.1e, J-dot q-dot %.1e (%s, tolerance "
                "1e-10)",
                postures, mass_matrix, nonlinear, tool_pose, tool_jacobian, tool_jdot_qdot,
                passed() ? "passed" : "FAILED");
  return buf;
}

namespace {
double relative_difference(const Eigen::MatrixXd& dart, const Eigen::MatrixXd& ours) {
  return (dart - ours).cwiseAbs().maxCoeff() / std::max(1.0, ours.cwiseAbs().maxCoeff());
}
}  // namespace

DartModelCheck check_dart_panda(const osftde::SpatialChain<double, 7>& model, DartPanda& dart_panda) {
  DartModelCheck c;
  dart::dynamics::Skeleton& skel = *dart_panda.skeleton;
  // The ready posture, zero, and three postures away from both, with velocities.
  constexpr int kPostures = 5;
  for (int p = 0; p < kPostures; ++p) {
    osftde::Vec<double, 7> q, qd;
    for (int j = 0; j < 7; ++j) {
      if (p == 0) {
        const double ready[7] = {0, -M_PI / 4, 0, -3 * M_PI / 4, 0, M_PI / 2, M_PI / 4};
        q(j) = ready[j];
        qd(j) = 0;
      } else if (p == 1) {
        q(j) = 0;
        qd(j) = 0.5;
      } else {
        q(j) = 1.2 * std::sin(1.7 * j + 0.9 * p);
        qd(j) = 1.5 * std::cos(0.8 * j + 1.3 * p);
      }
    }
    skel.setPositions(Eigen::VectorXd(q));
    skel.setVelocities(Eigen::VectorXd(qd));

    osftde::SpatialKinematics<double, 7> kin;
    osftde::forward_kinematics(model, q, kin);
    const osftde::Mat<double, 7, 7> a = osftde::mass_matrix(model, kin);
    const osftde::Vec<double, 7> bg = osftde::nonlinear_effects(model, kin, qd);
    const osftde::Mat<double, 6, 7> j = osftde::tool_jacobian(model, kin);
    const osftde::Vec<double, 6> jdqd = osftde::tool_jdot_qdot(model, kin, qd);

    // DART's 6 x n Jacobians are angular rows first; ours linear first.
    Eigen::MatrixXd j_dart(6, 7);
    j_dart << dart_panda.tool->getLinearJacobian(), dart_panda.tool->getAngularJacobian();
    Eigen::VectorXd jdqd_dart(6);
    jdqd_dart << dart_panda.tool->getLinearJacobianDeriv() * skel.getVelocities(),
        dart_panda.tool->getAngularJacobianDeriv() * skel.getVelocities();
    const Eigen::Isometry3d& pose = dart_panda.tool->getWorldTransform();
    Eigen::MatrixXd pose_dart(3, 4), pose_ours(3, 4);
    pose_dart << pose.linear(), pose.translation();
    pose_ours << kin.tool_rotation, kin.tool_position;

    c.mass_matrix = std::max(c.mass_matrix, relative_difference(skel.getMassMatrix(), a));
    // The inverse DART computes on its own (articulated-body), against A^-1.
    c.mass_matrix = std::max(c.mass_matrix, relative_difference(skel.getInvMassMatrix(), a.inverse()));
    c.nonlinear = std::max(c.nonlinear, relative_difference(skel.getCoriolisAndGravityForces(), bg));
    c.tool_pose = std::max(c.tool_pose, relative_difference(pose_dart, pose_ours));
    c.tool_jacobian = std::max(c.tool_jacobian, relative_difference(j_dart, j));
    c.tool_jdot_qdot = std::max(c.tool_jdot_qdot, relative_difference(jdqd_dart, jdqd));
    ++c.postures;
  }
  return c;
}

}  // namespace bench
