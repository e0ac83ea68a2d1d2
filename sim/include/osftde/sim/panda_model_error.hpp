// The Gauss-principle scenario's model error on the Panda, one definition for
// the scenario (sim/src/gauss_scenario.cpp) and the offline nominal-inertia
// tool (targets/nominal_inertia_tool), which chooses A_bar from the model the
// controller believes in. Portable: core/ headers only.
#pragma once

#include "osftde/models/panda.hpp"

namespace osftde::sim {

// The Panda with its link masses and inertias x(1 + r), x(1 - r), x(1 + r), ...
// alternating link by link (a uniform scaling would leave the M^-1-weighted
// laws unchanged): the controller's model of `alternating_10pct` at r = 0.1.
template <typename Scalar>
SpatialChain<Scalar, 7> panda_alternating_model(Scalar relative_error) {
  SpatialChain<Scalar, 7> m = models::panda<Scalar>();
  for (int i = 0; i < 7; ++i) {
    const Scalar f = Scalar(1) + (i % 2 == 0 ? relative_error : -relative_error);
    m.mass[i] *= f;
    m.inertia[i] *= f;
  }
  return m;
}

}  // namespace osftde::sim
