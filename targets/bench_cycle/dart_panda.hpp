// The Panda as a DART skeleton, built programmatically from the same
// osftde::SpatialChain<double, 7> the other Panda rows use (no URDF: the
// installed DART has no dart-utils-urdf, and the parameters must be ours
// bit for bit). One-time construction, outside any timed loop.
//
// Mapping (spatial_chain.hpp -> DART):
//   joint i: RevoluteJoint (PrismaticJoint for a prismatic joint) whose
//     transform from the parent body is (tree_rotation[i], tree_translation[i]),
//     transform from the child body the identity (our link frame is the joint
//     frame after the joint motion), axis axis[i] (DART's axis is in the joint
//     frame, as ours);
//   body i: Inertia(mass[i], com[i], inertia[i]) (DART's moment of inertia is
//     about the centre of mass, in the body frame, as ours);
//   tool: an EndEffector on the last body at (tool_rotation, tool_translation);
//   gravity: Skeleton::setGravity(gravity).
// check_dart_panda compares DART's dynamics with ours at a few postures.
#pragma once

#include <string>

#include <dart/dynamics/EndEffector.hpp>
#include <dart/dynamics/Skeleton.hpp>

#include "osftde/spatial_chain.hpp"

namespace bench {

struct DartPanda {
  dart::dynamics::SkeletonPtr skeleton;
  dart::dynamics::EndEffector* tool = nullptr;  // owned by the skeleton
};

DartPanda make_dart_panda(const osftde::SpatialChain<double, 7>& model);

// DART's mass matrix, Coriolis + gravity forces, tool pose, tool Jacobian
// (world coordinates) and J-dot q-dot against osftde::mass_matrix,
// nonlinear_effects, forward_kinematics, tool_jacobian and tool_jdot_qdot.
struct DartModelCheck {
  int postures = 0;
  double mass_matrix = 0;      // max |A_dart - A| / max(1, max |A|), over the postures
  double nonlinear = 0;        // (C + g)_dart against b + g, same scaling
  double tool_pose = 0;        // position [m] and rotation entries
  double tool_jacobian = 0;    // 6 x 7, linear rows then angular
  double tool_jdot_qdot = 0;   // 6
  double max() const;
  bool passed(double tolerance = 1e-10) const { return max() <= tolerance; }
  std::string summary() const;  // one line
};

DartModelCheck check_dart_panda(const osftde::SpatialChain<double, 7>& model, DartPanda& dart_panda);

}  // namespace bench
