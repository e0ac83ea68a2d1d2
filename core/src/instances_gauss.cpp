// The Gauss-principle controller the product ships (the figure-eight
// experiment's end-effector position law, any metric), compiled once; see
// instances_osftde.cpp.
#include "osftde/controllers/gauss.hpp"

namespace osftde {

template class GaussController<SpatialChain<double, 7>, ToolPositionTask>;

}  // namespace osftde
