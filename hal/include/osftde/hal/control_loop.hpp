// The firmware's loop, wired once for any bus and controller: the control
// task (bus + controller, hal::ControlTask), a supervision task (the bus's slow
// work and the watchdog) and a telemetry slot, run by hal::CyclicExecutive on
// a static schedule. `after_cycle(torque, task)` is called after every control
// cycle and returns false to end the run; the loop also ends after
// `max_ticks` releases or when stop_flag (if given) becomes true, which makes
// the control task ask the drives for a quick stop first and run until they
// report standstill (or their stop timeout).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>

#include "osftde/hal/control_task.hpp"
#include "osftde/hal/cyclic_executive.hpp"
#include "osftde/hal/trace.hpp"

namespace osftde::hal {

struct ControlLoopStats {
  SafeStopReason stop_reason = SafeStopReason::none;
  ControlMode final_mode = ControlMode::bringing_up;
  LoopCounters loop{};
  LatencyHistogram<> wakeup_latency{};
  LatencyHistogram<> control_compute{};
};

template <typename Clock, typename Bus, typename Controller, typename ReferenceSource, typename AfterCycle>
ControlLoopStats run_control_loop(Clock& clock, Bus& bus, Controller& controller, const StaticSchedule<3>& schedule,
                                  const typename ControlTask<Bus, Controller>::Config& task_config,
                                  std::uint64_t max_ticks, ReferenceSource&& references_at, AfterCycle&& after_cycle,
                                  TraceSink& trace, std::FILE* report = nullptr,
                                  const std::atomic<bool>* stop_flag = nullptr) {
  // The control task's period, from the schedule (the samples' spacing).
  typename ControlTask<Bus, Controller>::Config config = task_config;
  config.period = schedule.tick_ns * static_cast<TimeNs>(schedule.tasks[0].period_ticks);
  ControlTask<Bus, Controller> task(bus, controller, trace, config);
  bool ending = false;
  // The control task ends the loop it runs in; the loop's type is known only below.
  void* loop_ptr = nullptr;
  void (*stop_loop)(void*) = nullptr;
  auto control = [&](std::uint64_t, TimeNs now) {
    if (!ending && stop_flag != nullptr && stop_flag->load(std::memory_order_relaxed)) {
      ending = true;
      task.request_stop(now);
    }
    const auto& tau = task.cycle(now, references_at);
    if (!ending && !after_cycle(tau, task)) {
      ending = true;
      task.request_stop(now);
    }
    // A fault before running (bring-up failed) ends the run too: nothing was enabled.
    if ((ending && task.mode() == ControlMode::stopped) || task.mode() == ControlMode::fault) stop_loop(loop_ptr);
  };
  auto supervision = [&](std::uint64_t, TimeNs now) { task.supervise(now); };
  auto telemetry = [](std::uint64_t, TimeNs) {};
  CyclicExecutive<Clock, 3, decltype(control), decltype(supervision), decltype(telemetry)> loop(
      clock, schedule, trace, control, supervision, telemetry);
  loop_ptr = &loop;
  stop_loop = [](void* p) { static_cast<decltype(loop)*>(p)->stop(); };
  if (report) loop.set_report_stream(report);
  loop.run(max_ticks);
  ControlLoopStats s;
  s.stop_reason = task.stop_reason();
  s.final_mode = task.mode();
  s.loop = loop.counters();
  s.wakeup_latency = loop.wakeup_latency();
  s.control_compute = loop.task_compute(0);
  return s;
}

}  // namespace osftde::hal
