// The osf_kdl rows: peer_osf.hpp's OSF law on Orocos KDL (Debian's
// liborocos-kdl-dev), the library most ROS arm controllers use, with the
// Panda as a KDL::Chain built from the same osftde::SpatialChain<double, 7>
// the other Panda rows use. Compiled only when CMake found KDL
// (OSFTDE_BENCH_HAVE_KDL).
//
// Mapping (spatial_chain.hpp -> KDL): segment i has the joint
// Joint(origin = tree_translation[i], axis = tree_rotation[i] axis[i], RotAxis)
// (a rotation about that line of link i-1's frame, which KDL composes with the
// segment's tip frame) and the tip frame (tree_rotation[i], tree_translation[i]),
// so the tip frame after the joint motion is our link frame, in which
// RigidBodyInertia(mass, com, inertia about the centre of mass) is given, as
// ours. A prismatic joint slides along the same axis (origin zero: KDL's
// translation joint only adds axis q to the tip frame). The tool is a last,
// fixed segment with tip (tool_rotation, tool_translation), no inertia.
//
// Per step, what a KDL user calls: ChainDynParam::JntToMass (A),
// JntToCoriolis (C(q, q-dot) q-dot) and JntToGravity (g), A^-1 by Eigen's LLT
// of KDL's matrix (KDL has no inverse of its own), ChainFkSolverPos_recursive
// (tool pose), ChainJntToJacSolver (6 x 7: linear rows, then angular; base
// frame, reference point the tool) and ChainJntToJacDotSolver (J-dot q-dot,
// hybrid representation: the same frame and reference point).
// GCC 12 with AVX (OSFTDE_HOST_ISA=x86-64-v3) reports -Warray-bounds inside
// Eigen's 4-wide packet loads where the dynamic-size vectors of peer_osf.hpp
// (the peers' own style) are assigned from fixed 3-vectors: the 4-wide loop
// it warns about is unreachable at run-time size 3, a false positive of the
// optimiser (as for the float instances in core/CMakeLists.txt). For this
// translation unit only; -Werror stays on for every other warning.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif
#include <memory>
#include <string>

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/config.h>

#include "peer_osf.hpp"

namespace bench {

namespace {

KDL::Vector to_kdl(const Eigen::Vector3d& v) { return KDL::Vector(v(0), v(1), v(2)); }
KDL::Frame to_kdl(const Eigen::Matrix3d& r, const Eigen::Vector3d& p) {
  return KDL::Frame(KDL::Rotation(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2)),
                    to_kdl(p));
}

// The solvers keep references to the chain: it lives on the heap, so a
// KdlDynamics may be moved.
std::unique_ptr<KDL::Chain> make_kdl_chain(const osftde::SpatialChain<double, 7>& model) {
  auto chain = std::make_unique<KDL::Chain>();
  for (std::size_t i = 0; i < 7; ++i) {
    const Eigen::Vector3d axis = model.tree_rotation[i] * model.axis[i];  // in link i-1's frame
    const bool revolute = model.type[i] == osftde::JointType::revolute;
    const KDL::Joint joint("joint" + std::to_string(i + 1),
                           revolute ? to_kdl(model.tree_translation[i]) : KDL::Vector::Zero(), to_kdl(axis),
                           revolute ? KDL::Joint::RotAxis : KDL::Joint::TransAxis);
    const Eigen::Matrix3d& c = model.inertia[i];
    const KDL::RigidBodyInertia inertia(model.mass[i], to_kdl(model.com[i]),
                                        KDL::RotationalInertia(c(0, 0), c(1, 1), c(2, 2), c(0, 1), c(0, 2), c(1, 2)));
    chain->addSegment(KDL::Segment("link" + std::to_string(i + 1), joint,
                                   to_kdl(model.tree_rotation[i], model.tree_translation[i]), inertia));
  }
  chain->addSegment(KDL::Segment("tool", KDL::Joint(KDL::Joint::Fixed), to_kdl(model.tool_rotation, model.tool_translation)));
  return chain;
}

class KdlDynamics {
 public:
  explicit KdlDynamics(const osftde::SpatialChain<double, 7>& model)
      : chain_(make_kdl_chain(model)),
        dynamics_(std::make_unique<KDL::ChainDynParam>(*chain_, to_kdl(model.gravity))),
        fk_(std::make_unique<KDL::ChainFkSolverPos_recursive>(*chain_)),
        jacobian_solver_(std::make_unique<KDL::ChainJntToJacSolver>(*chain_)),
        jdot_solver_(std::make_unique<KDL::ChainJntToJacDotSolver>(*chain_)),
        state_(chain_->getNrOfJoints()),
        mass_(chain_->getNrOfJoints()),
        coriolis_(chain_->getNrOfJoints()),
        gravity_(chain_->getNrOfJoints()),
        jacobian_(chain_->getNrOfJoints()) {}

  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
    state_.q.data = q;
    state_.qdot.data = dq;
    dynamics_->JntToMass(state_.q, mass_);
    dynamics_->JntToCoriolis(state_.q, state_.qdot, coriolis_);
    dynamics_->JntToGravity(state_.q, gravity_);
    inertia_inverse_ = mass_.data.llt().solve(Eigen::MatrixXd::Identity(q.size(), q.size()));
    nonlinear_ = coriolis_.data + gravity_.data;
    fk_->JntToCart(state_.q, frame_);
    jacobian_solver_->JntToJac(state_.q, jacobian_);
    jdot_solver_->JntToJacDot(state_, jdot_qdot_);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) pose_.linear()(r, c) = frame_.M(r, c);
      pose_.translation()(r) = frame_.p(r);
    }
  }
  const Eigen::MatrixXd& inertia() { return mass_.data; }
  const Eigen::MatrixXd& inertia_inverse() { return inertia_inverse_; }
  const Eigen::VectorXd& nonlinear() { return nonlinear_; }
  const Eigen::Isometry3d& tool_pose() { return pose_; }
  Eigen::MatrixXd jacobian(bool angular) { return jacobian_.data.middleRows(angular ? 3 : 0, 3); }
  Eigen::VectorXd jdot_qdot(bool angular, const Eigen::VectorXd& /*dq: already in the state*/) {
    const KDL::Vector& v = angular ? jdot_qdot_.rot : jdot_qdot_.vel;
    return Eigen::Vector3d(v(0), v(1), v(2));
  }

 private:
  std::unique_ptr<KDL::Chain> chain_;
  std::unique_ptr<KDL::ChainDynParam> dynamics_;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk_;
  std::unique_ptr<KDL::ChainJntToJacSolver> jacobian_solver_;
  std::unique_ptr<KDL::ChainJntToJacDotSolver> jdot_solver_;
  KDL::JntArrayVel state_;
  KDL::JntSpaceInertiaMatrix mass_;
  KDL::JntArray coriolis_, gravity_;
  KDL::Jacobian jacobian_;
  KDL::Frame frame_;
  KDL::Twist jdot_qdot_;
  Eigen::MatrixXd inertia_inverse_;
  Eigen::VectorXd nonlinear_;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
};

}  // namespace

std::string add_kdl_cases(CaseList& out) {
  return add_peer_cases<Kind::osf_kdl, KdlDynamics>(out, std::string("Orocos KDL ") + KDL_VERSION_STRING);
}

}  // namespace bench
