// The Panda's double-precision kinematics and dynamics, which several unit-test
// translation units evaluate (the Gauss-principle tests, the spatial-chain and
// FLOP-count tests): compiled once, in panda_instances.cpp, instead of in each
// of them (test_gauss.cpp: 44.6 CPU-s instead of 48.9 under ASan at -O0). The
// tests call the same templates; only where they are instantiated changes.
// spatial_chain.hpp's alone: these units need not see spatial_tasks.hpp.
#pragma once

#include "osftde/models/panda.hpp"
#include "osftde/spatial_chain.hpp"

// panda_instances.cpp defines OSFTDE_PANDA_INSTANCES: one list, both uses.
#ifdef OSFTDE_PANDA_INSTANCES
#define OSFTDE_PANDA_EXTERN
#else
#define OSFTDE_PANDA_EXTERN extern
#endif

namespace osftde {

OSFTDE_PANDA_EXTERN template SpatialChain<double, 7> models::panda<double>();
OSFTDE_PANDA_EXTERN template ForwardKinematicsPlan<7> plan_forward_kinematics(const SpatialChain<double, 7>&);
OSFTDE_PANDA_EXTERN template void forward_kinematics(const SpatialChain<double, 7>&, const ForwardKinematicsPlan<7>&,
                                                     const Vec<double, 7>&, SpatialKinematics<double, 7>&);
OSFTDE_PANDA_EXTERN template void forward_kinematics(const SpatialChain<double, 7>&, const Vec<double, 7>&,
                                                     SpatialKinematics<double, 7>&);
OSFTDE_PANDA_EXTERN template Mat<double, 6, 7> tool_jacobian(const SpatialChain<double, 7>&,
                                                             const SpatialKinematics<double, 7>&);
OSFTDE_PANDA_EXTERN template Vec<double, 6> tool_jdot_qdot(const SpatialChain<double, 7>&,
                                                           const SpatialKinematics<double, 7>&, const Vec<double, 7>&);
OSFTDE_PANDA_EXTERN template Vec<double, 7> inverse_dynamics(const SpatialChain<double, 7>&,
                                                             const SpatialKinematics<double, 7>&, const Vec<double, 7>&,
                                                             const Vec<double, 7>&, double);
OSFTDE_PANDA_EXTERN template Vec<double, 7> nonlinear_effects(const SpatialChain<double, 7>&,
                                                              const SpatialKinematics<double, 7>&, const Vec<double, 7>&);
OSFTDE_PANDA_EXTERN template Vec<double, 7> gravity_torque(const SpatialChain<double, 7>&,
                                                           const SpatialKinematics<double, 7>&);
OSFTDE_PANDA_EXTERN template Mat<double, 7, 7> mass_matrix(const SpatialChain<double, 7>&,
                                                           const SpatialKinematics<double, 7>&);

}  // namespace osftde

#undef OSFTDE_PANDA_EXTERN
