// The osf_dart rows: peer_osf.hpp's OSF law on DART (Debian's libdart-dev),
// the Panda as a DART skeleton built programmatically from the same
// osftde::SpatialChain<double, 7> the other Panda rows use (no URDF: the
// installed DART has no dart-utils-urdf, and the parameters must be ours bit
// for bit). Compiled only when CMake found DART (OSFTDE_BENCH_HAVE_DART).
//
// Mapping (spatial_chain.hpp -> DART):
//   joint i: RevoluteJoint (PrismaticJoint for a prismatic joint) whose
//     transform from the parent body is (tree_rotation[i], tree_translation[i]),
//     transform from the child body the identity (our link frame is the joint
//     frame after the joint motion), axis axis[i] (in the joint frame, as ours);
//   body i: Inertia(mass[i], com[i], inertia[i]) (about the centre of mass, in
//     the body frame, as ours);
//   tool: an EndEffector on the last body at (tool_rotation, tool_translation);
//   gravity: Skeleton::setGravity(gravity).
// Per step: Skeleton::setPositions / setVelocities, then A^-1 from
// getInvMassMatrix (DART's own, articulated-body), b + g from
// getCoriolisAndGravityForces, the tool's pose, linear / angular Jacobians and
// their classic derivatives from the EndEffector, A from getMassMatrix (only
// with the posture behaviour).
// GCC 12 with AVX (OSFTDE_HOST_ISA=x86-64-v3) reports -Warray-bounds inside
// Eigen's 4-wide packet loads where the dynamic-size vectors of peer_osf.hpp
// (the peers' own style) are assigned from fixed 3-vectors: the 4-wide loop
// it warns about is unreachable at run-time size 3, a false positive of the
// optimiser (as for the float instances in core/CMakeLists.txt). For this
// translation unit only; -Werror stays on for every other warning.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif
#include <string>

#include <dart/config.hpp>
#include <dart/dynamics/BodyNode.hpp>
#include <dart/dynamics/EndEffector.hpp>
#include <dart/dynamics/Inertia.hpp>
#include <dart/dynamics/PrismaticJoint.hpp>
#include <dart/dynamics/RevoluteJoint.hpp>
#include <dart/dynamics/Skeleton.hpp>

#include "peer_osf.hpp"

namespace bench {

namespace {

class DartDynamics {
 public:
  explicit DartDynamics(const osftde::SpatialChain<double, 7>& model) : skeleton_(dart::dynamics::Skeleton::create("panda")) {
    using namespace dart::dynamics;
    BodyNode* parent = nullptr;
    for (std::size_t i = 0; i < 7; ++i) {
      Eigen::Isometry3d parent_to_joint = Eigen::Isometry3d::Identity();
      parent_to_joint.linear() = model.tree_rotation[i];
      parent_to_joint.translation() = model.tree_translation[i];
      BodyNode::Properties body;
      body.mName = "link" + std::to_string(i + 1);
      body.mInertia = Inertia(model.mass[i], model.com[i], model.inertia[i]);
      const std::string joint = "joint" + std::to_string(i + 1);
      parent = model.type[i] == osftde::JointType::revolute
                   ? add_body<RevoluteJoint>(parent, joint, parent_to_joint, model.axis[i], body)
                   : add_body<PrismaticJoint>(parent, joint, parent_to_joint, model.axis[i], body);
    }
    Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
    tool.linear() = model.tool_rotation;
    tool.translation() = model.tool_translation;
    tool_ = parent->createEndEffector("tool");
    tool_->setDefaultRelativeTransform(tool, /*useNow=*/true);
    skeleton_->setGravity(model.gravity);
  }

  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
    skeleton_->setPositions(q);
    skeleton_->setVelocities(dq);
  }
  const Eigen::MatrixXd& inertia() { return skeleton_->getMassMatrix(); }
  const Eigen::MatrixXd& inertia_inverse() { return skeleton_->getInvMassMatrix(); }
  const Eigen::VectorXd& nonlinear() { return skeleton_->getCoriolisAndGravityForces(); }
  const Eigen::Isometry3d& tool_pose() { return tool_->getWorldTransform(); }
  Eigen::MatrixXd jacobian(bool angular) {
    return angular ? Eigen::MatrixXd(tool_->getAngularJacobian()) : Eigen::MatrixXd(tool_->getLinearJacobian());
  }
  Eigen::VectorXd jdot_qdot(bool angular, const Eigen::VectorXd& dq) {
    return angular ? Eigen::VectorXd(tool_->getAngularJacobianDeriv() * dq)
                   : Eigen::VectorXd(tool_->getLinearJacobianDeriv() * dq);
  }

 private:
  template <typename JointT>
  dart::dynamics::BodyNode* add_body(dart::dynamics::BodyNode* parent, const std::string& name,
                                     const Eigen::Isometry3d& parent_to_joint, const Eigen::Vector3d& axis,
                                     const dart::dynamics::BodyNode::Properties& body) {
    typename JointT::Properties joint;
    joint.mName = name;
    joint.mT_ParentBodyToJoint = parent_to_joint;
    joint.mT_ChildBodyToJoint = Eigen::Isometry3d::Identity();
    joint.mAxis = axis;
    return skeleton_->template createJointAndBodyNodePair<JointT>(parent, joint, body).second;
  }

  dart::dynamics::SkeletonPtr skeleton_;
  dart::dynamics::EndEffector* tool_ = nullptr;  // owned by the skeleton
};

}  // namespace

std::string add_dart_cases(CaseList& out) {
  return add_peer_cases<Kind::osf_dart, DartDynamics>(out, std::string("DART ") + DART_VERSION);
}

}  // namespace bench
