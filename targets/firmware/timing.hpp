// The firmware's HIL timing mode (firmware --timing): the cyclic exchange of a
// CANopen master with N drives, paced on the wall clock, measured per cycle.
// See timing.cpp.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "osftde/hal/canopen/master.hpp"

namespace osftde::firmware {

// A control step to run inside the cycle, between the TPDOs and the RPDOs:
// q, qd in, tau out, N = the drive count.
struct TimingStep {
  const char* name = nullptr;
  void (*step)(void* self, const double* q, const double* qd, double* tau) = nullptr;
  void* self = nullptr;
};
// The product's shipped OSFTDE configuration with `drives` joints (3: the
// paper's arm, 7: the Panda's target row); false if there is none
// (timing_step.cpp).
bool shipped_step(int drives, TimingStep& out);

struct TimingOptions {
  double period = 1e-3;        // [s], the SYNC period
  int cycles = 1000;           // measured cycles (after the drives are enabled)
  double collect_fraction = 0.8;  // the TPDO deadline, as a fraction of the period after the SYNC
  const char* environment = "native";  // how the kernel's vcan runs (the JSON says it)
  const TimingStep* step = nullptr;    // runs in every cycle (its torque is not sent: zero)
};

// Brings the drives up, enables them, runs `cycles` measured cycles with zero
// torque (and o.step, if given, inside each), quick-stops and disables them.
// Prints a summary and sets `json` (nullptr: none) to one object, the row of
// the timing table (drives, buses, rate_hz, ..., wake_us, ..., driver_cpu_us).
// Returns 0, or 1 if bring-up or enabling failed (json untouched).
int run_timing(hal::canopen::CanOpenMaster& master, const hal::canopen::MasterConfig& config,
               const TimingOptions& o, nlohmann::ordered_json* json);

}  // namespace osftde::firmware
