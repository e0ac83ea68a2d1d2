// The model-based baselines the product ships (OSF, eqs. 34-37, and the
// pseudo-inverse controller of Fig. 2a), compiled once; see instances_osftde.cpp.
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"

namespace osftde {

template class OsfController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
template class OsfController<SpatialChain<double, 7>, ToolPositionTask>;
template class OsfController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask>;
template class PseudoInverseController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;

}  // namespace osftde
