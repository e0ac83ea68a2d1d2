// Static schedule: a compile-time table of tasks, each with a period that is a
// multiple of the base tick, a time budget, and a fixed order (ArduPilot's
// scheduler table, checked by the compiler).
//
//   constexpr hal::StaticSchedule<3> kSchedule{
//       1'000'000, 100,                           // 1 ms tick, hyperperiod 100 ticks
//       {{{"control", 1, 400'000}, {"supervision", 10, 100'000}, {"telemetry", 100, 200'000}}}};
//   static_assert(kSchedule.valid());
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "osftde/hal/time.hpp"

namespace osftde::hal {

struct ScheduledTask {
  const char* name;
  std::uint32_t period_ticks;  // runs at ticks t with t % period_ticks == 0
  TimeNs budget_ns;            // worst-case compute time allowed per run
};

template <std::size_t K>
struct StaticSchedule {
  TimeNs tick_ns;
  std::uint32_t hyperperiod_ticks;
  std::array<ScheduledTask, K> tasks;

  constexpr bool periods_divide_hyperperiod() const {
    for (const auto& t : tasks)
      if (t.period_ticks == 0 || hyperperiod_ticks % t.period_ticks != 0) return false;
    return hyperperiod_ticks > 0;
  }
  // In every tick of the hyperperiod, the budgets of the tasks due then fit in the tick.
  constexpr bool budgets_fit_tick() const {
    for (std::uint32_t tick = 0; tick < hyperperiod_ticks; ++tick) {
      TimeNs sum = 0;
      for (const auto& t : tasks) {
        if (t.budget_ns <= 0) return false;
        if (tick % t.period_ticks == 0) sum += t.budget_ns;
      }
      if (sum > tick_ns) return false;
    }
    return true;
  }
  constexpr bool valid() const { return tick_ns > 0 && periods_divide_hyperperiod() && budgets_fit_tick(); }
  constexpr bool due(std::size_t task, std::uint64_t tick) const { return tick % tasks[task].period_ticks == 0; }
};

}  // namespace osftde::hal
