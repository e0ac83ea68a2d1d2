// A controller against the plant through the firmware's loop, as the drives
// would see it: the in-process bus over the plant, hal::ControlTask, and
// hal::CyclicExecutive running a control, a supervision and a telemetry task.
// Both papers' scenarios run through this one function; what they measure is
// their `after_cycle` callback, called after every control cycle with the
// torque the task commanded and the task itself.
#pragma once

#include <cstdint>
#include <cstdio>

#include "osftde/hal/control_task.hpp"
#include "osftde/hal/cyclic_executive.hpp"
#include "osftde/hal/posix_clock.hpp"
#include "osftde/hal/trace.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/virtual_clock.hpp"

namespace osftde::sim {

// What the loop itself reports after a run.
struct InProcessRunStats {
  bool safe_stop = false;                     // the control task latched a safe stop
  hal::LoopCounters loop{};                   // ticks, overruns, skipped ticks
  hal::LatencyHistogram<> wakeup_latency{};   // meaningful with real-time pacing
  hal::LatencyHistogram<> control_compute{};  // control task incl. the in-process plant step
};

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

template <typename Plant, typename Controller, typename ReferenceSource, typename AfterCycle>
InProcessRunStats run_in_process_loop(ScenarioClock& clock, Plant& plant, Controller& controller,
                                      const hal::StaticSchedule<3>& schedule, std::uint64_t ticks,
                                      ReferenceSource&& references_at, AfterCycle&& after_cycle,
                                      std::FILE* report = nullptr) {
  using Bus = InProcessBus<typename Plant::Scalar, Plant::N, Plant>;
  Bus bus(plant);
  hal::RingTrace<256> trace;
  hal::ControlTask<Bus, Controller> task(bus, controller, trace, {});
  auto control = [&](std::uint64_t, hal::TimeNs now) { after_cycle(task.cycle(now, references_at), task); };
  auto supervision = [&](std::uint64_t, hal::TimeNs now) { task.supervise(now); };
  auto telemetry = [](std::uint64_t, hal::TimeNs) {};
  hal::CyclicExecutive<ScenarioClock, 3, decltype(control), decltype(supervision), decltype(telemetry)> loop(
      clock, schedule, trace, control, supervision, telemetry);
  if (report) loop.set_report_stream(report);  // at the end, and on SIGUSR1
  loop.run(ticks);
  InProcessRunStats stats;
  stats.safe_stop = task.stopped();
  stats.loop = loop.counters();
  stats.wakeup_latency = loop.wakeup_latency();
  stats.control_compute = loop.task_compute(0);
  return stats;
}

}  // namespace osftde::sim
