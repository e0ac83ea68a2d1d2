// The one controller configuration this image runs, instantiated for the
// target: the paper arm's OSFTDE (core/src/instances_osftde.cpp compiles it
// with the Panda's configurations, which the image does not use and which
// made its cross build 85.5 CPU-s instead of 56). The
// same explicit instantiation definition as core's, under core's warning set.
#include "osftde/controllers/osftde.hpp"

namespace osftde {

template class OsftdeController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;

}  // namespace osftde
