// The overactuated joint-space controller the product ships (the Gauss paper's
// 2-DOF arm with agonist-antagonist pairs, eq. 21), compiled once; see
// instances_osftde.cpp.
#include "osftde/controllers/overactuated.hpp"

namespace osftde {

template class OveractuatedController<PlanarChain<double, 2>, 4>;
// With a biarticular pair spanning both joints (sim/overactuated_scenario.hpp).
template class OveractuatedController<PlanarChain<double, 2>, 6>;

}  // namespace osftde
