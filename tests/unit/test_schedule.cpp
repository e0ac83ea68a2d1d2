// Static schedule and cyclic loop, driven by a virtual clock: no sleeps, no
// threads, deterministic.
#include <vector>

#include "osftde/hal/cyclic_executive.hpp"
#include "osftde/hal/latency_histogram.hpp"
#include "osftde/hal/control_monitor.hpp"
#include "osftde/sim/virtual_clock.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using hal::kNsPerMs;
using hal::kNsPerUs;
using hal::TimeNs;

namespace {
constexpr hal::StaticSchedule<3> kGood{
    kNsPerMs, 100, {{{"control", 1, 400 * kNsPerUs}, {"supervision", 10, 100 * kNsPerUs}, {"telemetry", 100, 200 * kNsPerUs}}}};
static_assert(kGood.valid(), "a schedule that fits is accepted at compile time");

constexpr hal::StaticSchedule<2> kPeriodDoesNotDivide{kNsPerMs, 100, {{{"a", 1, 100}, {"b", 7, 100}}}};
static_assert(!kPeriodDoesNotDivide.periods_divide_hyperperiod(), "7 does not divide 100");
static_assert(!kPeriodDoesNotDivide.valid(), "rejected at compile time");

// Each fits alone, but at tick 0 (and every 10th) both run: 1.1 ms in a 1 ms tick.
constexpr hal::StaticSchedule<2> kBudgetsOverflow{kNsPerMs, 10, {{{"a", 1, 600 * kNsPerUs}, {"b", 10, 500 * kNsPerUs}}}};
static_assert(!kBudgetsOverflow.budgets_fit_tick(), "budgets of co-scheduled tasks exceed the tick");
static_assert(!kBudgetsOverflow.valid(), "rejected at compile time");

struct Calls {
  std::vector<std::uint64_t> ticks;
  std::vector<TimeNs> releases;
};
}  // namespace

TEST_GROUP(Schedule){};

TEST(Schedule, TasksRunAtTheirRatesInTableOrderOnExactReleases) {
  sim::VirtualClock clock(5 * kNsPerMs);
  hal::RingTrace<64> trace;
  Calls control, supervision, telemetry;
  std::vector<int> order;
  auto a = [&](std::uint64_t t, TimeNs r) { control.ticks.push_back(t); control.releases.push_back(r); order.push_back(0); };
  auto b = [&](std::uint64_t t, TimeNs r) { supervision.ticks.push_back(t); supervision.releases.push_back(r); order.push_back(1); };
  auto c = [&](std::uint64_t t, TimeNs r) { telemetry.ticks.push_back(t); telemetry.releases.push_back(r); order.push_back(2); };
  hal::CyclicExecutive<sim::VirtualClock, 3, decltype(a), decltype(b), decltype(c)> loop(clock, kGood, trace, a, b, c);
  control.ticks.reserve(1000);
  loop.run(1000);
  CHECK_EQUAL(1000u, control.ticks.size());
  CHECK_EQUAL(100u, supervision.ticks.size());
  CHECK_EQUAL(10u, telemetry.ticks.size());
  for (std::size_t i = 0; i < control.ticks.size(); ++i) {
    CHECK_EQUAL(i, control.ticks[i]);
    CHECK_EQUAL(5 * kNsPerMs + static_cast<TimeNs>(i) * kNsPerMs, control.releases[i]);
  }
  for (std::size_t i = 0; i < telemetry.ticks.size(); ++i) CHECK_EQUAL(100 * i, telemetry.ticks[i]);
  // Tick 0: control, supervision, telemetry in that order.
  CHECK_EQUAL(0, order[0]);
  CHECK_EQUAL(1, order[1]);
  CHECK_EQUAL(2, order[2]);
  CHECK_EQUAL(0u, loop.counters().overruns);
}

TEST(Schedule, OverrunSkipsAheadInsteadOfBursting) {
  sim::VirtualClock clock;
  hal::RingTrace<64> trace;
  Calls control;
  auto a = [&](std::uint64_t t, TimeNs r) {
    control.ticks.push_back(t);
    control.releases.push_back(r);
    clock.advance(t == 10 ? 2500 * kNsPerUs : 100 * kNsPerUs);  // tick 10 takes 2.5 ticks
  };
  auto b = [&](std::uint64_t, TimeNs) {};
  auto c = [&](std::uint64_t, TimeNs) {};
  hal::CyclicExecutive<sim::VirtualClock, 3, decltype(a), decltype(b), decltype(c)> loop(clock, kGood, trace, a, b, c);
  loop.run(20);
  // Ticks 11 and 12 have passed by the time tick 10's work ends: both are dropped.
  CHECK_EQUAL(1u, loop.counters().overruns);
  CHECK_EQUAL(2u, loop.counters().ticks_skipped);
  CHECK_EQUAL(18u, control.ticks.size());
  CHECK_EQUAL(10u, control.ticks[10]);
  CHECK_EQUAL(13u, control.ticks[11]);
  CHECK_EQUAL(13 * kNsPerMs, control.releases[11]);  // next release on the original grid
  for (std::size_t i = 1; i < control.releases.size(); ++i)
    CHECK(control.releases[i] - control.releases[i - 1] >= kNsPerMs);  // never two runs per release
  CHECK_EQUAL(1u, trace.count(hal::TraceEvent::overrun));
  // 2.5 ms > 400 us budget once.
  CHECK_EQUAL(1u, loop.budget_breaches(0));
}

TEST(Schedule, BudgetBreachesAreCountedPerTask) {
  sim::VirtualClock clock;
  hal::RingTrace<64> trace;
  auto a = [&](std::uint64_t, TimeNs) { clock.advance(300 * kNsPerUs); };
  auto b = [&](std::uint64_t, TimeNs) { clock.advance(150 * kNsPerUs); };  // budget 100 us
  auto c = [&](std::uint64_t, TimeNs) {};
  hal::CyclicExecutive<sim::VirtualClock, 3, decltype(a), decltype(b), decltype(c)> loop(clock, kGood, trace, a, b, c);
  loop.run(100);
  CHECK_EQUAL(0u, loop.budget_breaches(0));
  CHECK_EQUAL(10u, loop.budget_breaches(1));
  CHECK_EQUAL(0u, loop.budget_breaches(2));
  CHECK_EQUAL(10u, trace.count(hal::TraceEvent::budget_breach));
  CHECK_EQUAL(300 * kNsPerUs, loop.task_compute(0).max());
  CHECK_EQUAL(0u, loop.counters().overruns);
}

TEST(Schedule, WakeUpLatencyIsRecordedPerTick) {
  sim::VirtualClock clock(0, 37 * kNsPerUs);  // the scheduler always wakes 37 us late
  hal::RingTrace<8> trace;
  auto a = [&](std::uint64_t, TimeNs) { clock.advance(200 * kNsPerUs); };
  auto b = [&](std::uint64_t, TimeNs) {};
  auto c = [&](std::uint64_t, TimeNs) {};
  hal::CyclicExecutive<sim::VirtualClock, 3, decltype(a), decltype(b), decltype(c)> loop(clock, kGood, trace, a, b, c);
  loop.run(500);
  const auto& h = loop.wakeup_latency();
  CHECK_EQUAL(500u, h.count());
  // The first release is "now", so it is not slept for; the other 499 are late by 37 us.
  CHECK_EQUAL(499u, h.bin(37));
  CHECK_EQUAL(37 * kNsPerUs, h.max());
  CHECK_EQUAL(0, h.min());
  CHECK_EQUAL(200 * kNsPerUs, loop.cycle_compute().min());
}

TEST_GROUP(Timing){};

TEST(Timing, HistogramStatisticsAndOverflow) {
  hal::LatencyHistogram<10> h;
  for (int i = 0; i < 98; ++i) h.add(2 * kNsPerUs + 500);
  h.add(7 * kNsPerUs);
  h.add(50 * kNsPerUs);  // beyond 10 bins
  CHECK_EQUAL(100u, h.count());
  CHECK_EQUAL(98u, h.bin(2));
  CHECK_EQUAL(1u, h.bin(7));
  CHECK_EQUAL(1u, h.overflow());
  CHECK_EQUAL(50 * kNsPerUs, h.max());
  CHECK_EQUAL(2 * kNsPerUs + 500, h.min());
  CHECK_EQUAL(3 * kNsPerUs, h.quantile(0.5));
  DOUBLES_EQUAL((98.0 * 2500 + 7000 + 50000) / 100.0, h.mean(), 1e-9);
}

TEST(Timing, StallMonitorFiresOnceAfterItsTimeoutWithoutProgress) {
  hal::Watchdog w;
  hal::StallMonitor m(w, 5 * kNsPerMs);
  CHECK(!m.check(0));
  CHECK(!m.check(100 * kNsPerMs));  // not armed before the first kick
  w.kick();
  CHECK(!m.check(101 * kNsPerMs));  // progress seen at 101 ms
  CHECK(!m.check(106 * kNsPerMs));
  w.kick();
  CHECK(!m.check(106 * kNsPerMs + 1));  // a kick in time: seen at 106 ms + 1
  CHECK(!m.check(111 * kNsPerMs + 1));
  CHECK(!w.tripped());
  CHECK(m.check(111 * kNsPerMs + 2));  // 5 ms + 1 ns without a change
  CHECK(w.tripped());
  CHECK_EQUAL(111 * kNsPerMs + 2, m.fired_at());
  CHECK_EQUAL(106 * kNsPerMs + 1, m.last_progress());
  w.kick();
  CHECK(!m.check(112 * kNsPerMs));  // once: a late kick does not undo the latch
  CHECK(w.tripped());
}

TEST(Timing, StallMonitorRestartsItsTimerOnEveryKick) {
  hal::Watchdog w;
  hal::StallMonitor m(w, kNsPerMs);
  for (int i = 0; i < 3; ++i) w.kick();
  CHECK_EQUAL(3u, w.kicks());
  CHECK(!m.check(0));
  w.kick();
  CHECK(!m.check(2 * kNsPerMs));  // a change resets the timer, whatever the gap before
  CHECK(m.check(3 * kNsPerMs + 1));
}
