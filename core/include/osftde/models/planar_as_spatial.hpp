// A planar chain (osftde/planar_chain.hpp) as a spatial chain with the same
// dynamics: z-axis revolute joints in the x-y plane, link i along its x axis,
// joint i+1 at (l_i, 0, 0) in link i's frame, gravity along -y as the planar
// model has it. The planar model only knows I_zz; the spatial inertia is that
// of a lamina in the link's x-y plane, diag(0.3, 0.7, 1) I_i (I_xx + I_yy =
// I_zz, positive definite), which leaves the planar motion's dynamics equal.
// Header-only, Eigen only, no heap.
#pragma once

#include "osftde/planar_chain.hpp"
#include "osftde/spatial_chain.hpp"

namespace osftde::models {

template <typename Scalar, int N>
SpatialChain<Scalar, N> planar_as_spatial(const PlanarChain<Scalar, N>& p) {
  SpatialChain<Scalar, N> s;
  for (int i = 0; i < N; ++i) {
    s.type[i] = JointType::revolute;
    s.tree_rotation[i].setIdentity();
    s.tree_translation[i] = Vec3<Scalar>(i == 0 ? Scalar(0) : p.length[i - 1], Scalar(0), Scalar(0));
    s.axis[i] = Vec3<Scalar>::UnitZ();
    s.mass[i] = p.mass[i];
    s.com[i] = Vec3<Scalar>(p.com[i], Scalar(0), Scalar(0));
    s.inertia[i] = Vec3<Scalar>(Scalar(0.3) * p.inertia[i], Scalar(0.7) * p.inertia[i], p.inertia[i]).asDiagonal();
  }
  s.tool_rotation.setIdentity();
  s.tool_translation = Vec3<Scalar>(p.length[N - 1], Scalar(0), Scalar(0));
  s.gravity = Vec3<Scalar>(Scalar(0), -p.gravity, Scalar(0));
  return s;
}

}  // namespace osftde::models
