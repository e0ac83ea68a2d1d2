// PlanarPlant / SpatialPlant: the rigid-body plant of rigid_body_plant.hpp for
// the planar and the spatial chains.
#pragma once

#include "osftde/sim/rigid_body_plant.hpp"
