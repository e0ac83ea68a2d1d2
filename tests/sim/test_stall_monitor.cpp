// A stalled control task and its monitor, with a real thread: the paper arm's
// OSFTDE through the firmware's loop (hal::run_control_loop over the
// in-process bus, on virtual time), the monitor a hal::MonitorThread on the
// monotonic clock. A controller wrapper sleeps inside one step (the control
// task stalls in the middle of a cycle, as a thread that is preempted or
// blocked would); the monitor must latch the stop while the control thread
// still sleeps, and the control task, when it wakes, must not send the
// torque it computed: zero torque, reason watchdog, from then on.
#include <pthread.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "osftde/controllers/osftde.hpp"
#include "osftde/hal/control_loop.hpp"
#include "osftde/hal/linux/monitor_thread.hpp"
#include "osftde/hal/linux/posix_clock.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/virtual_clock.hpp"
#include "paper_arm_case.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using hal::kNsPerMs;
using hal::TimeNs;

namespace {
using Osftde = test::PaperArmOsftde;
using Plant = sim::PlanarPlant<double, 3>;
using Bus = sim::InProcessBus<double, 3>;

// OSFTDE whose step number `stall_step` first sleeps `stall` of wall time.
struct StallingOsftde {
  using Scalar = double;
  static constexpr int N = 3;
  using References = Osftde::References;
  static constexpr bool kTakesStepInterval = true;
  Osftde inner;
  long stall_step = -1;
  TimeNs stall = 0;
  long steps = 0;
  TimeNs stall_begin = 0, stall_end = 0;  // monotonic clock
  Vec<double, 3> stalled_torque = Vec<double, 3>::Zero();  // what the stalled step computed

  void reset() { inner.reset(); }
  StepOutput<double, 3> step(const JointMeasurement<double, 3>& m, const References& r,
                             const StepInterval<double, 3>& since) {
    if (steps++ == stall_step) {
      hal::PosixClock clock;
      stall_begin = clock.now();
      clock.sleep_until(stall_begin + stall);
      stall_end = clock.now();
      const StepOutput<double, 3> out = inner.step(m, r, since);
      stalled_torque = out.torque;
      return out;
    }
    return inner.step(m, r, since);
  }
};

struct StallRun {
  Plant plant{plant_config()};
  Bus bus{plant};
  StallingOsftde controller{Osftde(test::paper_arm_osftde_config(100.0))};
  Osftde::References refs = test::paper_arm_hold_at(test::kPaperArmQ0, 0.0, 0.05);  // a 0.05 rad turn: torque all along
  hal::RingTrace<64> trace;
  hal::Watchdog watchdog;
  // What the monitor's own stop saw: when, and from which thread.
  std::atomic<TimeNs> stop_at{0};
  std::atomic<bool> stop_from_control_thread{false};
  pthread_t control_thread = pthread_self();
  std::vector<double> commands;  // |tau|_inf of every cycle after the latch, and the cycles
  long cycles = 0, cycles_after_trip = 0, nonzero_after_trip = 0;
  hal::ControlLoopStats stats{};

  StallRun() { plant.reset(test::kPaperArmQ0); }
  static Plant::Config plant_config() {
    Plant::Config c;
    c.model = paper_3dof_arm<double>();
    return c;
  }

  // Runs `ticks` ticks of the loop with the monitor (timeout, poll) watching.
  bool run(std::uint64_t ticks, TimeNs timeout, TimeNs poll) {
    auto on_stall = [this](TimeNs now) {
      stop_from_control_thread.store(pthread_equal(pthread_self(), control_thread) != 0);
      stop_at.store(now);
    };
    hal::MonitorThread<decltype(on_stall)> monitor(watchdog, timeout, poll, on_stall);
    if (!monitor.start()) return false;
    hal::ControlTask<Bus, StallingOsftde>::Config tc;
    tc.envelope = test::paper_arm_wide_envelope();
    tc.watchdog = &watchdog;
    constexpr hal::StaticSchedule<3> schedule{
        kNsPerMs, 100, {{{"control", 1, 600'000}, {"supervision", 10, 100'000}, {"telemetry", 100, 200'000}}}};
    sim::VirtualClock clock;
    auto references = [&](TimeNs) -> const Osftde::References& { return refs; };
    auto after_cycle = [&](const Vec<double, 3>& tau, const auto&) {
      ++cycles;
      if (watchdog.tripped()) {
        ++cycles_after_trip;
        if (!tau.isZero(0.0)) ++nonzero_after_trip;
      }
      return true;
    };
    stats = hal::run_control_loop(clock, bus, controller, schedule, tc, ticks, references, after_cycle, trace);
    monitor.stop();
    return true;
  }
};
}  // namespace

TEST_GROUP(StallMonitor){};

TEST(StallMonitor, StalledStepIsStoppedByTheMonitorThreadAndStaysStopped) {
  constexpr TimeNs kTimeout = 50 * kNsPerMs, kPoll = kNsPerMs, kStall = 600 * kNsPerMs;
  StallRun r;
  r.controller.stall_step = 200;
  r.controller.stall = kStall;
  CHECK(r.run(1000, kTimeout, kPoll));
  CHECK_EQUAL(201, r.controller.steps);  // no step after the stalled one
  CHECK(r.watchdog.tripped());
  const TimeNs stop_at = r.stop_at.load();
  std::printf("\n  stall began, monitor's stop after %.2f ms (timeout %.0f ms, poll %.0f ms: bound %.0f ms after the "
              "last kick); the step slept %.1f ms\n",
              (stop_at - r.controller.stall_begin) * 1e-6, kTimeout * 1e-6, kPoll * 1e-6, (kTimeout + 2 * kPoll) * 1e-6,
              (r.controller.stall_end - r.controller.stall_begin) * 1e-6);
  // The monitor's stop came from its own thread, while the control thread slept.
  CHECK(!r.stop_from_control_thread.load());
  CHECK(stop_at >= r.controller.stall_begin + kTimeout - kPoll);
  CHECK(stop_at < r.controller.stall_end);
  // The stalled step computed a torque; the cycle sent zero instead, and every cycle after.
  CHECK(!r.controller.stalled_torque.isZero(1e-6));
  CHECK(r.cycles_after_trip >= 1);
  CHECK_EQUAL(0, r.nonzero_after_trip);
  CHECK(r.bus.pending_torque().isZero(0.0));
  CHECK(r.stats.stop_reason == hal::SafeStopReason::watchdog);
  CHECK(r.stats.final_mode == hal::ControlMode::fault);  // which ends the loop
  CHECK(r.cycles < 1000);
}

TEST(StallMonitor, RunWithoutAStallIsNotStopped) {
  StallRun r;
  CHECK(r.run(2000, 50 * kNsPerMs, kNsPerMs));
  CHECK(!r.watchdog.tripped());
  CHECK_EQUAL(0, r.stop_at.load());
  CHECK(r.stats.stop_reason == hal::SafeStopReason::none);
  CHECK_EQUAL(2000, r.cycles);
  CHECK_EQUAL(2000u, r.watchdog.kicks());
}
