// The figure-eight scenario's pieces (gauss_scenario.cpp), for other runs of
// the Panda through the firmware's loop (targets/soak): the plant at the rest
// posture, the path, the OSFTDE and Gauss controllers of the scenario's rows
// and the loop's envelope (also the contact scenario's, contact_scenario.cpp).
#pragma once

#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/hal/safety_envelope.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/planar_plant.hpp"
#include "osftde/spatial_tasks.hpp"

namespace osftde::sim {

using PandaOsftde = OsftdeController<SpatialChain<double, 7>, ToolPositionTask>;
using PandaGauss = GaussController<SpatialChain<double, 7>, ToolPositionTask>;

// The true robot at the rest posture.
SpatialPlant<double, 7> gauss_plant(const GaussCaseModels& models, const GaussScenarioOptions& o);
// The path through the tool position at the rest posture.
FigureEight gauss_figure_eight(const GaussCaseModels& models, const GaussScenarioOptions& o, double cycle_time);
// OSFTDE: the position task and the null-space posture, A_bar^-1 of `nominal`.
PandaOsftde gauss_osftde(const GaussCaseModels& models, const GaussScenarioOptions& o, const GaussNominalInertia& nominal);
// The Gauss controllers' settings: the controller's model, the metric, the
// task gains, the null-space posture, the torque limits.
PandaGauss::Config gauss_controller_config(const GaussCaseModels& models, const GaussScenarioOptions& o, GaussMetric metric);
// The loop's envelope: the scenario's limits.
hal::SafetyEnvelope<double, 7> gauss_envelope(const GaussScenarioOptions& o);

}  // namespace osftde::sim
