// Options of a scenario run over a bus the caller does not simulate (the
// firmware's CANopen bus in HIL, or the in-process bus through the joint map
// that the HIL run must equal): shared by the paper's and the figure eight's
// over-bus cases (paper_scenario.hpp, gauss_scenario.hpp).
#pragma once

#include <atomic>
#include <cstdio>

#include "osftde/hal/control_loop.hpp"

namespace osftde::sim {

struct BusCaseOptions {
  hal::TimeNs collect_timeout = 500 * hal::kNsPerUs;  // on the bus's clock, after the SYNC
  hal::TimeNs enable_timeout = 2 * hal::kNsPerS;
  hal::TimeNs stop_timeout = 2 * hal::kNsPerS;  // stopping -> fault when the drives do not report standstill
  const std::atomic<bool>* stop = nullptr;
  std::FILE* report = nullptr;  // the loop's timing report (realtime runs)
  int actuation_delay = 0;      // the drives apply a torque this many cycles after it is written (0 or 1)
  // The control task's watchdog, shared with a monitor outside the loop
  // (hal/control_monitor.hpp; the firmware's monitor thread). Null: none.
  hal::Watchdog* watchdog = nullptr;
  // A test hook (firmware --stall-on-sigusr2): when non-zero, the control
  // thread sleeps this many ms after its current cycle, once (a stalled, not
  // dead, control thread), and sets it back to zero.
  std::atomic<int>* stall_ms = nullptr;
};

// A control schedule of the scenarios' shape at another period: control every
// tick (60 % of it), supervision every 10th, telemetry every 100th.
inline hal::StaticSchedule<3> scenario_schedule(hal::TimeNs tick_ns) {
  return {tick_ns, 100, {{{"control", 1, tick_ns * 6 / 10}, {"supervision", 10, tick_ns / 10},
                          {"telemetry", 100, tick_ns * 2 / 10}}}};
}

}  // namespace osftde::sim
