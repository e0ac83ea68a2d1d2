// The OSFTDE configurations the product ships, compiled once under core/'s
// strict flags (-Wall -Wextra -Wpedantic -Wshadow -Werror -fno-exceptions
// -fno-rtti) and linked through osftde::core; osftde.hpp declares them
// `extern template`, so no other translation unit instantiates them again.
#include "osftde/controllers/osftde.hpp"

namespace osftde {

template class OsftdeController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
template class OsftdeController<SpatialChain<double, 7>, ToolPositionTask>;
template class OsftdeController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask>;

}  // namespace osftde
