// OSFTDE's A_bar in the Gauss-principle scenario, as the offline tool chose it
// at build time (targets/nominal_inertia_tool; the grid and criterion are
// cmake/panda_nominal_inertia.cmake): one definition of the Panda's A_bar for
// host_sim's Gauss Table I, the firmware's figure eight and the tests. Needs
// the generated headers (link osftde::generated).
#pragma once

#include <vector>

#include "osftde/nominal_inertia_table.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde_generated/nominal_inertia_panda.hpp"
#include "osftde_generated/nominal_inertia_panda_alternating_10pct.hpp"

namespace osftde::sim {

// The table of the controller's model of a model error.
inline const NominalInertiaTable<7>& gauss_nominal_inertia_table(GaussModelError e) {
  return e == GaussModelError::alternating_10pct ? generated::panda_alternating_10pct : generated::panda;
}

inline GaussNominalInertia gauss_nominal_inertia(GaussModelError e) {
  const NominalInertiaTable<7>& t = gauss_nominal_inertia_table(e);
  GaussNominalInertia n;
  n.nominal_inertia = table_matrix<double, 7>(t.nominal_inertia);
  n.nominal_inertia_inverse = table_matrix<double, 7>(t.nominal_inertia_inverse);
  n.scale = t.scale;
  n.worst_energy_norm = t.worst_energy_norm;
  n.admissible = t.worst_energy_norm < 1.0;  // the tool emits no header otherwise
  return n;
}

// {exact model, alternating_10pct}, as run_gauss_table1 takes them.
inline std::vector<GaussNominalInertia> gauss_nominal_inertias() {
  return {gauss_nominal_inertia(GaussModelError::none), gauss_nominal_inertia(GaussModelError::alternating_10pct)};
}

}  // namespace osftde::sim
