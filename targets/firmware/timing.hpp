// The firmware's HIL timing mode (firmware --timing): the cyclic exchange of a
// CANopen master with N drives, paced on the wall clock, measured per cycle.
// See timing.cpp.
#pragma once

#include <cstdio>

#include "osftde/hal/canopen/master.hpp"

namespace osftde::firmware {

struct TimingOptions {
  double period = 1e-3;        // [s], the SYNC period
  int cycles = 1000;           // measured cycles (after the drives are enabled)
  double collect_fraction = 0.8;  // the TPDO deadline, as a fraction of the period after the SYNC
  const char* environment = "native";  // how the kernel's vcan runs (the JSON says it)
};

// Brings the drives up, enables them, runs `cycles` measured cycles with zero
// torque, quick-stops and disables them. Prints a summary and writes one JSON
// object to `json` (nullptr: none). Returns 0, or 1 if bring-up or enabling
// failed.
int run_timing(hal::canopen::CanOpenMaster& master, const hal::canopen::MasterConfig& config,
               const TimingOptions& o, std::FILE* json);

}  // namespace osftde::firmware
