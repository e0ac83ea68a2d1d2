// A controller against the plant through the firmware's loop, as the drives
// would see it: run_in_process_loop (in_process_run.hpp, on any clock; here on
// ScenarioClock, virtual or the host's monotonic clock).
// Both papers' scenarios run through that one function; what they measure is
// their `after_cycle` callback, called after every control cycle with the
// torque the task commanded and the task itself. run_case_on_bus() is the
// same for a bus the caller does not simulate (CANopen, or the in-process bus
// through a joint map): both papers' over-bus cases run through it.
#pragma once

#include <cstdint>
#include <cstdio>

#include "osftde/hal/control_loop.hpp"
#include "osftde/hal/linux/posix_clock.hpp"
#include "osftde/hal/trace.hpp"
#include "osftde/sim/bus_case.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/in_process_run.hpp"
#include "osftde/sim/virtual_clock.hpp"

namespace osftde::sim {

// The scenarios' clock: virtual time (as fast as the host computes, results
// independent of its speed) or the host's monotonic clock (real-time pacing).
// One type for both, so the whole loop is compiled once per controller.
class ScenarioClock {
 public:
  explicit ScenarioClock(bool realtime) : realtime_(realtime) {}
  hal::TimeNs now() const { return realtime_ ? posix_.now() : virtual_.now(); }
  void sleep_until(hal::TimeNs t) {
    if (realtime_) {
      posix_.sleep_until(t);
    } else {
      virtual_.sleep_until(t);
    }
  }

 private:
  bool realtime_;
  hal::PosixClock posix_{};
  VirtualClock virtual_{};
};

// A scenario over a bus, measured from the samples: the scenario's time starts
// at the first sample in running mode (bring-up and enabling take ticks
// before it); `record(t, q, qd, tau, status)` sees each running cycle's
// sample; after `steps + 1` of them, or when the task leaves running mode,
// the loop stops the drives and runs until they report standstill (or the
// stop times out). Returns the loop's stats; `running_cycles` counts records.
template <typename Bus, typename Controller, typename References, typename Record>
hal::ControlLoopStats run_case_on_bus(Bus& bus, Controller& controller,
                                      const hal::SafetyEnvelope<typename Controller::Scalar, Controller::N>& envelope,
                                      const hal::StaticSchedule<3>& schedule,
                                      std::uint64_t steps, bool realtime, const BusCaseOptions& b,
                                      References&& references, Record&& record, std::uint64_t& running_cycles) {
  running_cycles = 0;
  bool started = false;
  hal::TimeNs t0 = 0;
  auto scenario_time = [&](hal::TimeNs stamp) { return static_cast<double>(stamp - t0) * 1e-9; };
  auto references_at = [&](hal::TimeNs stamp) -> decltype(auto) {
    if (!started) {  // the first sample in running mode is the scenario's t = 0
      started = true;
      t0 = stamp;
    }
    return references(scenario_time(stamp));
  };
  auto after_cycle = [&](const auto& tau, const auto& task) {
    if (task.mode() != hal::ControlMode::running && running_cycles == 0) return true;  // bringing up, enabling
    const auto& s = task.last_sample();
    record(scenario_time(s.stamp), s.joints.q, s.joints.qd, tau, task.last_status());
    ++running_cycles;
    if (b.stall_ms != nullptr) {
      const int ms = b.stall_ms->exchange(0);
      if (ms > 0) {
        const hal::PosixClock wall;
        wall.sleep_until(wall.now() + ms * hal::kNsPerMs);
      }
    }
    return task.mode() == hal::ControlMode::running && running_cycles < steps + 1;
  };
  typename hal::ControlTask<Bus, Controller>::Config tc;
  tc.collect_timeout = b.collect_timeout;
  tc.enable_timeout = b.enable_timeout;
  tc.stop_timeout = b.stop_timeout;
  tc.actuation_delay = b.actuation_delay;
  tc.envelope = envelope;
  tc.watchdog = b.watchdog;
  hal::RingTrace<256> trace;
  ScenarioClock clock(realtime);
  const std::uint64_t max_ticks = steps + 1 + 600'000;  // room for bring-up, enabling and the stop
  return hal::run_control_loop(clock, bus, controller, schedule, tc, max_ticks, references_at, after_cycle, trace,
                               b.report, b.stop);
}

}  // namespace osftde::sim
