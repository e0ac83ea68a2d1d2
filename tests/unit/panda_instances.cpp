// The definitions of panda_instances.hpp's declarations.
#define OSFTDE_PANDA_INSTANCES
#include "panda_instances.hpp"
