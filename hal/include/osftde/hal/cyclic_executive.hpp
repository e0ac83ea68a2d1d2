// The cyclic loop: runs a StaticSchedule on a Clock. Each tick it sleeps until
// the tick's absolute release time, records the wake-up latency, runs the due
// tasks in table order, records each task's compute time and counts budget
// breaches. If a tick's work ends after the next release time (an overrun) it
// skips ahead to the next release still in the future instead of bursting to
// catch up, and counts the ticks it skipped.
//
// Tasks are callables `void(std::uint64_t tick, TimeNs release)`, bound in the
// same order as the table; the hot path is templates only (no virtual calls).
// The report (cyclictest style) is printed at the end of run() when a report
// stream is set, and on request: request_report() may be called from a signal
// handler; the loop prints after the current tick's work, between ticks.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <tuple>
#include <utility>

#include "osftde/hal/latency_histogram.hpp"
#include "osftde/hal/schedule.hpp"
#include "osftde/hal/trace.hpp"

namespace osftde::hal {

// Process-wide report request, for a signal handler (e.g. SIGUSR1) to set.
inline std::atomic<bool>& report_signal() {
  static std::atomic<bool> flag{false};
  return flag;
}

struct LoopCounters {
  std::uint64_t ticks_run = 0;
  std::uint64_t overruns = 0;       // ticks whose work ran past the next release
  std::uint64_t ticks_skipped = 0;  // releases dropped by skipping ahead
};

template <typename Clock, std::size_t K, typename... Tasks>
class CyclicExecutive {
  static_assert(sizeof...(Tasks) == K, "one callable per scheduled task");

 public:
  CyclicExecutive(Clock& clock, const StaticSchedule<K>& schedule, TraceSink& trace, Tasks... tasks)
      : clock_(clock), schedule_(schedule), trace_(trace), tasks_(std::move(tasks)...) {}

  // Runs until `ticks` releases have been consumed (run or skipped) or stop() is called.
  void run(std::uint64_t ticks) {
    TimeNs release = clock_.now();
    std::uint64_t tick = 0;
    stop_ = false;
    while (tick < ticks && !stop_) {
      clock_.sleep_until(release);
      const TimeNs wake = clock_.now();
      wakeup_latency_.add(wake - release);
      run_due(tick, release, std::make_index_sequence<K>{});
      const TimeNs done = clock_.now();
      cycle_compute_.add(done - wake);
      ++counters_.ticks_run;
      if ((report_requested_.exchange(false, std::memory_order_relaxed) ||
           report_signal().exchange(false, std::memory_order_relaxed)) && report_stream_)
        print_report(report_stream_);
      ++tick;
      release += schedule_.tick_ns;
      if (done > release) {
        // Overrun: skip every release that has already passed.
        const auto late = static_cast<std::uint64_t>((done - release) / schedule_.tick_ns) + 1;
        ++counters_.overruns;
        counters_.ticks_skipped += late;
        trace_.event(done, TraceEvent::overrun, static_cast<std::int64_t>(late));
        tick += late;
        release += static_cast<TimeNs>(late) * schedule_.tick_ns;
      }
    }
    if (report_stream_) print_report(report_stream_);
  }
  void stop() { stop_ = true; }
  void set_report_stream(std::FILE* f) { report_stream_ = f; }
  void request_report() { report_requested_.store(true, std::memory_order_relaxed); }

  const LoopCounters& counters() const { return counters_; }
  const LatencyHistogram<>& wakeup_latency() const { return wakeup_latency_; }
  const LatencyHistogram<>& cycle_compute() const { return cycle_compute_; }
  const LatencyHistogram<>& task_compute(std::size_t i) const { return task_compute_[i]; }
  std::uint64_t budget_breaches(std::size_t i) const { return breaches_[i]; }
  const StaticSchedule<K>& schedule() const { return schedule_; }

  void print_report(std::FILE* f) const {
    std::fprintf(f, "loop: %llu ticks run, %llu overruns, %llu ticks skipped (tick %.3f ms)\n",
                 static_cast<unsigned long long>(counters_.ticks_run),
                 static_cast<unsigned long long>(counters_.overruns),
                 static_cast<unsigned long long>(counters_.ticks_skipped),
                 static_cast<double>(schedule_.tick_ns) / 1e6);
    wakeup_latency_.print_summary(f, "wake-up");
    cycle_compute_.print_summary(f, "tick work");
    for (std::size_t i = 0; i < K; ++i) {
      task_compute_[i].print_summary(f, schedule_.tasks[i].name);
      std::fprintf(f, "%-12s budget %.1f us, breaches %llu\n", "", static_cast<double>(schedule_.tasks[i].budget_ns) / 1e3,
                   static_cast<unsigned long long>(breaches_[i]));
    }
  }

 private:
  template <std::size_t... I>
  void run_due(std::uint64_t tick, TimeNs release, std::index_sequence<I...>) {
    (run_one<I>(tick, release), ...);
  }
  template <std::size_t I>
  void run_one(std::uint64_t tick, TimeNs release) {
    if (!schedule_.due(I, tick)) return;
    const TimeNs t0 = clock_.now();
    std::get<I>(tasks_)(tick, release);
    const TimeNs dt = clock_.now() - t0;
    task_compute_[I].add(dt);
    if (dt > schedule_.tasks[I].budget_ns) {
      ++breaches_[I];
      trace_.event(t0 + dt, TraceEvent::budget_breach, static_cast<std::int64_t>(I));
    }
  }

  Clock& clock_;
  StaticSchedule<K> schedule_;
  TraceSink& trace_;
  std::tuple<Tasks...> tasks_;
  LoopCounters counters_{};
  LatencyHistogram<> wakeup_latency_{};
  LatencyHistogram<> cycle_compute_{};
  std::array<LatencyHistogram<>, K> task_compute_{};
  std::array<std::uint64_t, K> breaches_{};
  bool stop_ = false;
  std::FILE* report_stream_ = nullptr;
  std::atomic<bool> report_requested_{false};
};

}  // namespace osftde::hal
