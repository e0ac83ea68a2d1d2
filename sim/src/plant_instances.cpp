// The rigid-body plants of the paper's 3-DOF arm and of the Panda, compiled
// once (rigid_body_plant.hpp declares them extern).
#include "osftde/sim/rigid_body_plant.hpp"

namespace osftde::sim {

template class RigidBodyPlant<PlanarChain<double, 3>>;
template class RigidBodyPlant<SpatialChain<double, 7>>;

}  // namespace osftde::sim
