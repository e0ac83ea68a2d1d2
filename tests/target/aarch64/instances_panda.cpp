// The Panda and Gauss-principle configurations the cross-built unit tests use
// (test_gauss*.cpp, test_contact_controllers.cpp, test_spatial.cpp and the
// no-allocation and FLOP-count tests), the same
// explicit instantiation definitions as core/src/instances_*.cpp for these
// four classes, and the Panda's kinematics and dynamics that
// tests/unit/panda_instances.hpp declares. Under core's warning set.
#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/overactuated.hpp"

#define OSFTDE_PANDA_INSTANCES
#include "panda_instances.hpp"

namespace osftde {

template class GaussController<SpatialChain<double, 7>, ToolPositionTask>;
template class OsftdeController<SpatialChain<double, 7>, ToolPositionTask>;
template class OsfController<SpatialChain<double, 7>, ToolPositionTask>;
template class OveractuatedController<PlanarChain<double, 2>, 4>;

}  // namespace osftde
