// A controller against the plant through the firmware's loop, on any Clock:
// the in-process bus over the plant in hal::run_control_loop (the control
// task, supervision, telemetry on the static schedule). Portable (no OS
// header, no allocation): the host scenarios run it on ScenarioClock
// (in_process_loop.hpp), the Cortex-M7 image on its SysTick clock.
#pragma once

#include <cstdint>
#include <cstdio>

#include "osftde/hal/control_loop.hpp"
#include "osftde/hal/trace.hpp"
#include "osftde/sim/in_process_bus.hpp"

namespace osftde::sim {

// What the loop itself reports after a run.
struct InProcessRunStats {
  bool safe_stop = false;                     // the control task latched a safe stop
  hal::SafeStopReason stop_reason = hal::SafeStopReason::none;  // and why
  hal::LoopCounters loop{};                   // ticks, overruns, skipped ticks
  hal::LatencyHistogram<> wakeup_latency{};   // meaningful with real-time pacing
  hal::LatencyHistogram<> control_compute{};  // control task incl. the in-process plant step
};

// `after_cycle(torque, task)` after every control cycle; the scenario runs
// its `ticks` to the end, also after a safe stop.
template <typename Clock, typename Plant, typename Controller, typename ReferenceSource, typename AfterCycle>
InProcessRunStats run_in_process_loop(Clock& clock, Plant& plant, Controller& controller,
                                      const hal::SafetyEnvelope<typename Plant::Scalar, Plant::N>& envelope,
                                      const hal::StaticSchedule<3>& schedule, std::uint64_t ticks,
                                      ReferenceSource&& references_at, AfterCycle&& after_cycle,
                                      std::FILE* report = nullptr) {
  using Bus = InProcessBus<typename Plant::Scalar, Plant::N, Plant>;
  Bus bus(plant);
  hal::RingTrace<256> trace;
  auto every_cycle = [&](const auto& tau, const auto& task) {
    after_cycle(tau, task);
    return true;  // the scenario runs its ticks to the end, also after a safe stop
  };
  typename hal::ControlTask<Bus, Controller>::Config tc;
  tc.envelope = envelope;  // the scenario's limits (required: hal/safety_envelope.hpp)
  const hal::ControlLoopStats s =
      hal::run_control_loop(clock, bus, controller, schedule, tc, ticks, references_at, every_cycle, trace, report);
  InProcessRunStats stats;
  stats.safe_stop = s.stop_reason != hal::SafeStopReason::none;
  stats.stop_reason = s.stop_reason;
  stats.loop = s.loop;
  stats.wakeup_latency = s.wakeup_latency;
  stats.control_compute = s.control_compute;
  return stats;
}

}  // namespace osftde::sim
