// The control task over the in-process bus: one-cycle-late application of
// commands, and the defined reaction to a drive that stops answering, a drive
// fault, a NaN sensor value, a rejected command and a stalled loop.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/LU>

#include "alloc_counter.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/hal/control_monitor.hpp"
#include "osftde/hal/control_task.hpp"
#include "osftde/hal/cyclic_executive.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/virtual_clock.hpp"
#include "paper_arm_case.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using hal::kNsPerMs;

namespace {
using Arm = PlanarChain<double, 3>;
using Osftde = OsftdeController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
using Bus = sim::InProcessBus<double, 3>;
using Plant = sim::PlanarPlant<double, 3>;
const Vec<double, 3> kQ0(0.5, 1.0, 0.5);

struct Rig {
  Arm arm = paper_3dof_arm<double>();
  Plant plant{make_plant_config(arm)};
  Bus bus{plant};
  Osftde controller{make_controller_config(arm)};
  hal::RingTrace<64> trace;
  hal::ControlTask<Bus, Osftde> task{bus, controller, trace, task_config()};
  Osftde::References refs;

  Rig() {
    plant.reset(kQ0);
    PlanarKinematics<double, 3> k;
    forward_kinematics(arm, kQ0, k);
    std::get<0>(refs).position = end_effector_pose(k).head<2>();
    std::get<1>(refs).position(0) = end_effector_pose(k)(2);
  }
  // The loop's envelope: far from anything these tests command.
  static hal::ControlTask<Bus, Osftde>::Config task_config() {
    hal::ControlTask<Bus, Osftde>::Config c;
    c.envelope = test::paper_arm_wide_envelope();
    return c;
  }
  static Plant::Config make_plant_config(const Arm& a) {
    Plant::Config c;
    c.model = a;
    return c;
  }
  static Osftde::Config make_controller_config(const Arm& a) {
    PlanarKinematics<double, 3> k;
    forward_kinematics(a, kQ0, k);
    Osftde::Config c{a, mass_matrix(a, k).inverse(), 1e-3, {}, Vec<double, 3>::Constant(100.0)};
    std::get<0>(c.gains).kp.setConstant(100.0);
    std::get<0>(c.gains).kv.setConstant(20.0);
    std::get<1>(c.gains).kp.setConstant(100.0);
    std::get<1>(c.gains).kv.setConstant(20.0);
    return c;
  }
  const Vec<double, 3>& cycle(hal::TimeNs now) {
    return task.cycle(now, [&](hal::TimeNs) -> const Osftde::References& { return refs; });
  }
};
// The rig's arm under a second task that kicks a watchdog a monitor may trip.
struct WatchedRig {
  Rig rig;
  hal::Watchdog watchdog;
  hal::ControlTask<Bus, Osftde> task{rig.bus, rig.controller, rig.trace, config(watchdog)};
  static hal::ControlTask<Bus, Osftde>::Config config(hal::Watchdog& w) {
    hal::ControlTask<Bus, Osftde>::Config c = Rig::task_config();
    c.watchdog = &w;
    return c;
  }
  const Vec<double, 3>& cycle(hal::TimeNs now) {
    return task.cycle(now, [&](hal::TimeNs) -> const Osftde::References& { return rig.refs; });
  }
};
}  // namespace

TEST_GROUP(ControlTask){};

TEST(ControlTask, BusAppliesACommandDuringTheFollowingPeriod) {
  Arm arm = paper_3dof_arm<double>();
  Plant::Config pc;
  pc.model = arm;
  Plant plant(pc);
  plant.reset(kQ0);
  Plant reference(pc);
  reference.reset(kQ0);
  Bus bus(plant);
  hal::JointSample<double, 3> s;
  CHECK(bus.read(s) == hal::BusResult::ok);  // t = 0, no step yet
  DOUBLES_EQUAL(0.0, plant.time(), 0.0);
  const Vec<double, 3> tau(3.0, -1.0, 0.5);
  CHECK(bus.write(tau) == hal::BusResult::ok);
  CHECK(bus.read(s) == hal::BusResult::ok);  // the plant has now held tau over [0, L)
  reference.step(tau);
  CHECK((s.joints.q - reference.q()).norm() == 0.0);
  CHECK((s.joints.qd - reference.qd()).norm() == 0.0);
  CHECK_EQUAL(1000000, s.stamp);
}

TEST(ControlTask, BusRejectsNonFiniteCommandAndAppliesZero) {
  Plant::Config pc;
  pc.model = paper_3dof_arm<double>();
  Plant plant(pc);
  plant.reset(kQ0);
  Bus bus(plant);
  Vec<double, 3> tau(1.0, std::numeric_limits<double>::quiet_NaN(), 0.0);
  CHECK(bus.write(tau) == hal::BusResult::rejected);
  CHECK(bus.pending_torque().isZero(0.0));
  CHECK_EQUAL(1u, bus.stats().rejected_commands);
}

TEST(ControlTask, DriveThatStopsAnsweringLeadsToSafeStop) {
  Rig rig;
  for (int i = 0; i < 20; ++i) rig.cycle(i * kNsPerMs);
  CHECK(!rig.task.stopped());
  const Vec<double, 3> holding = rig.task.command();
  CHECK(!holding.isZero(0.0));  // holding against gravity
  rig.bus.drop_samples(true);
  for (int i = 20; i < 23; ++i) {
    CHECK(rig.cycle(i * kNsPerMs) == holding);  // no sample: the last torque again (hold_last)
    CHECK(!rig.task.stopped());                 // up to 3 misses are tolerated
  }
  rig.cycle(23 * kNsPerMs);
  CHECK(rig.task.stopped());
  CHECK(rig.task.stop_reason() == hal::SafeStopReason::missed_samples);
  rig.bus.drop_samples(false);
  CHECK(rig.cycle(24 * kNsPerMs).isZero(0.0));  // latched until reset
  rig.task.reset();
  rig.cycle(25 * kNsPerMs);
  CHECK(!rig.task.stopped());
  CHECK(!rig.task.command().isZero(0.0));
}

TEST(ControlTask, MissedSampleTorqueZeroCommandsNoTorqueWithoutASample) {
  Rig rig;
  hal::ControlTask<Bus, Osftde>::Config c = Rig::task_config();
  c.missed_sample_torque = hal::MissedSampleTorque::zero;
  hal::ControlTask<Bus, Osftde> task{rig.bus, rig.controller, rig.trace, c};
  auto cycle = [&](int i) { return task.cycle(i * kNsPerMs, [&](hal::TimeNs) -> const Osftde::References& { return rig.refs; }); };
  for (int i = 0; i < 20; ++i) cycle(i);
  rig.bus.drop_samples(true);
  CHECK(cycle(20).isZero(0.0));
  CHECK(!task.stopped());
  rig.bus.drop_samples(false);
  CHECK(!cycle(21).isZero(0.0));
}

TEST(ControlTask, DriveFaultLeadsToSafeStop) {
  Rig rig;
  rig.cycle(0);
  rig.bus.set_fault_bits(0x4);
  CHECK(rig.cycle(kNsPerMs).isZero(0.0));
  CHECK(rig.task.stop_reason() == hal::SafeStopReason::drive_fault);
}

TEST(ControlTask, NanFromASensorLeadsToSafeStop) {
  Rig rig;
  rig.cycle(0);
  // A sensor glitch: the plant state itself reads NaN.
  rig.plant.reset(Vec<double, 3>(0.5, std::numeric_limits<double>::quiet_NaN(), 0.5));
  CHECK(rig.cycle(kNsPerMs).isZero(0.0));
  CHECK(rig.task.stop_reason() == hal::SafeStopReason::controller_fault);
  CHECK(rig.task.last_status() == StepStatus::fault_invalid_measurement);
}

// The monitor's latch, checked by hand here (the real thread, a stalled step
// and the loop: test_stall_monitor.cpp).
TEST(ControlTask, WatchdogLatchStopsTheTaskAtItsNextCycle) {
  WatchedRig w;
  hal::Watchdog& watchdog = w.watchdog;
  Rig& rig = w.rig;
  hal::ControlTask<Bus, Osftde>& task = w.task;
  auto cycle = [&](hal::TimeNs now) { return w.cycle(now); };
  hal::StallMonitor monitor(watchdog, 5 * kNsPerMs);  // on its own clock: times given by hand
  CHECK(!monitor.check(0));                           // not armed: no kick yet
  for (int i = 0; i < 3; ++i) cycle(i * kNsPerMs);
  CHECK_EQUAL(3u, watchdog.kicks());
  CHECK(!monitor.check(100 * kNsPerMs));  // progress seen: armed from here
  rig.plant.reset(Vec<double, 3>(0.6, 0.9, 0.5));  // away from the reference: the controller's torque is not zero
  CHECK(!cycle(3 * kNsPerMs).isZero(0.0));
  CHECK(!monitor.check(101 * kNsPerMs));
  CHECK(!monitor.check(106 * kNsPerMs));  // 5 ms since the change was seen: not beyond
  CHECK(!task.stopped());
  CHECK(monitor.check(106 * kNsPerMs + 1));
  CHECK(watchdog.tripped());
  CHECK(!monitor.check(200 * kNsPerMs));  // once
  CHECK(cycle(4 * kNsPerMs).isZero(0.0));
  CHECK(task.stop_reason() == hal::SafeStopReason::watchdog);
  CHECK(task.mode() == hal::ControlMode::fault);
  CHECK(rig.bus.pending_torque().isZero(0.0));
  task.reset();  // refused: the monitor took the drives; a new bring-up is needed
  CHECK(task.mode() == hal::ControlMode::fault);
  CHECK(cycle(5 * kNsPerMs).isZero(0.0));
}

TEST(ControlTask, LostLinkSeenBySupervisionLeadsToSafeStop) {
  Rig rig;
  for (int i = 0; i < 5; ++i) rig.cycle(i * kNsPerMs);
  rig.task.supervise(5 * kNsPerMs);
  CHECK(!rig.task.stopped());
  rig.bus.lose_link(true);
  rig.task.supervise(6 * kNsPerMs);
  CHECK(rig.task.stop_reason() == hal::SafeStopReason::link_lost);
  CHECK(rig.task.mode() == hal::ControlMode::stopping);
  CHECK(rig.cycle(7 * kNsPerMs).isZero(0.0));
}

// After a stall the woken thread may run its supervision before its next
// cycle, when the drives' heartbeats have timed out too (HIL check
// firmware_stall): the stop's reason is the stall, and the mode fault at once.
TEST(ControlTask, SupervisionObeysTheWatchdogLatchBeforeItJudgesTheLink) {
  WatchedRig w;
  hal::Watchdog& watchdog = w.watchdog;
  Rig& rig = w.rig;
  hal::ControlTask<Bus, Osftde>& task = w.task;
  auto cycle = [&](hal::TimeNs now) { return w.cycle(now); };
  for (int i = 0; i < 3; ++i) cycle(i * kNsPerMs);
  CHECK(task.mode() == hal::ControlMode::running);
  watchdog.trip();        // the monitor, during the stall
  rig.bus.lose_link(true);  // the drives' heartbeats timed out meanwhile
  task.supervise(3 * kNsPerMs);
  CHECK(task.stop_reason() == hal::SafeStopReason::watchdog);
  CHECK(task.mode() == hal::ControlMode::fault);
  CHECK(cycle(4 * kNsPerMs).isZero(0.0));
  CHECK(task.stop_reason() == hal::SafeStopReason::watchdog);
}

// Wraps the rig's controller and keeps the wrench each step was given: the
// task passes the sample's wrench to a controller whose step takes one.
struct WrenchRecorder {
  using Scalar = double;
  static constexpr int N = 3;
  using References = Osftde::References;
  static constexpr bool kTakesStepInterval = true;
  Osftde& inner;
  WrenchMeasurement<double> last{};
  int steps = 0;
  StepOutput<double, 3> step(const JointMeasurement<double, 3>& m, const References& refs,
                             const StepInterval<double, 3>& since, const WrenchMeasurement<double>& wrench) {
    last = wrench;
    ++steps;
    return inner.step(m, refs, since, wrench);
  }
  void reset() { inner.reset(); }
};

TEST(ControlTask, TheSamplesWrenchReachesAControllerThatTakesOne) {
  Rig rig;  // its plant has no force/torque sensor
  Plant::Config pc = Rig::make_plant_config(rig.arm);
  pc.force_sensor.enabled = true;
  pc.force_sensor.bias << 1.5, -2.0, 0.25, 0.0, 0.0, 0.125;  // no contact, no noise, no filter: the reading is the bias
  Plant plant(pc);
  plant.reset(kQ0);
  Bus bus(plant);
  WrenchRecorder sensed{rig.controller}, bare{rig.controller};
  hal::ControlTask<Bus, WrenchRecorder>::Config tc;
  tc.envelope = test::paper_arm_wide_envelope();
  hal::ControlTask<Bus, WrenchRecorder> with_sensor(bus, sensed, rig.trace, tc);
  hal::ControlTask<Bus, WrenchRecorder> without(rig.bus, bare, rig.trace, tc);
  auto refs = [&](hal::TimeNs) -> const Osftde::References& { return rig.refs; };
  for (int i = 0; i < 3; ++i) with_sensor.cycle(i * kNsPerMs, refs);
  CHECK_EQUAL(3, sensed.steps);
  CHECK(sensed.last.valid);
  CHECK(sensed.last.force == Vec3<double>(1.5, -2.0, 0.25));
  CHECK(sensed.last.moment == Vec3<double>(0.0, 0.0, 0.125));
  for (int i = 0; i < 3; ++i) without.cycle(i * kNsPerMs, refs);
  CHECK_EQUAL(3, bare.steps);
  CHECK_FALSE(bare.last.valid);  // no sensor: invalid, never a stale or made-up reading
  static_assert(hal::StepTakesWrench<void, WrenchRecorder, JointMeasurement<double, 3>, Osftde::References,
                                     StepInterval<double, 3>, WrenchMeasurement<double>>::value);
  static_assert(!hal::StepTakesWrench<void, WrenchRecorder, JointMeasurement<double, 3>, Osftde::References,
                                      WrenchMeasurement<double>>::value);
}

TEST(ControlTask, WholeLoopDoesNotAllocate) {
  // Loop + control task + controller + in-process bus + plant, 200 ticks.
  Rig rig;
  sim::VirtualClock clock;
  constexpr hal::StaticSchedule<2> schedule{kNsPerMs, 10, {{{"control", 1, 800'000}, {"supervision", 10, 100'000}}}};
  static_assert(schedule.valid(), "schedule fits");
  auto control = [&](std::uint64_t, hal::TimeNs now) { rig.cycle(now); };
  auto supervise = [&](std::uint64_t, hal::TimeNs now) { rig.task.supervise(now); };
  hal::CyclicExecutive<sim::VirtualClock, 2, decltype(control), decltype(supervise)> loop(clock, schedule, rig.trace,
                                                                                           control, supervise);
  test::CountAllocations count;
  loop.run(200);
  CHECK_EQUAL(0u, count.count());
  CHECK(!rig.task.stopped());
  CHECK_EQUAL(200u, rig.bus.stats().reads);
}

TEST(ControlTask, ModeMachineIsTracedAndImmediateOverTheInProcessBus) {
  Rig rig;
  CHECK(rig.task.mode() == hal::ControlMode::bringing_up);
  rig.cycle(0);  // bring-up and enabling are immediate: the first tick controls
  CHECK(rig.task.mode() == hal::ControlMode::running);
  CHECK_EQUAL(1u, rig.bus.stats().reads);  // one sample, taken by the running cycle
  CHECK_EQUAL(2u, rig.trace.count(hal::TraceEvent::mode_change));  // -> enabling, -> running
  CHECK(!rig.cycle(kNsPerMs).isZero(0.0));  // holding against gravity (the TDE term from the 2nd step on)
  rig.task.request_stop(kNsPerMs);
  CHECK(rig.cycle(2 * kNsPerMs).isZero(0.0));
  CHECK(rig.task.mode() == hal::ControlMode::stopped);  // the in-process drives stop at once
  CHECK(rig.task.stop_reason() == hal::SafeStopReason::requested);
  CHECK(rig.bus.pending_torque().isZero(0.0));
  CHECK_EQUAL(4u, rig.trace.count(hal::TraceEvent::mode_change));  // -> stopping, -> stopped
  rig.task.reset();
  rig.cycle(3 * kNsPerMs);
  CHECK(rig.task.mode() == hal::ControlMode::running);
  CHECK(!rig.cycle(4 * kNsPerMs).isZero(0.0));
}

TEST(ControlTask, EveryStopReasonHasAReactionInTheOneTable) {
  // kFaultReactions lists each reason once; a reason missing from it would fall back to disable.
  for (int r = 1; r <= static_cast<int>(hal::SafeStopReason::force_sensor_lost); ++r) {
    int found = 0;
    for (const auto& f : hal::kFaultReactions) found += f.reason == static_cast<hal::SafeStopReason>(r);
    CHECK_EQUAL(1, found);
  }
  CHECK(hal::reaction_to(hal::SafeStopReason::missed_samples) == hal::DriveRequest::quick_stop);
  CHECK(hal::reaction_to(hal::SafeStopReason::bring_up_failed) == hal::DriveRequest::disable);
}

// The torque envelope (hal/safety_envelope.hpp), the last step before the bus.
TEST(ControlTask, EnvelopeClampsAndRateLimitsAgainstAnIndependentReplay) {
  hal::SafetyEnvelope<double, 3> e;
  e.limit = Vec<double, 3>(10.0, 5.0, 2.0);
  e.rate_limit = Vec<double, 3>(1000.0, 500.0, 100.0);  // N m/s: 1, 0.5, 0.1 N m per 1 ms
  CHECK(!e.valid());  // the joint range is not stated yet
  e.position_min.setConstant(-1.0);
  e.position_max.setConstant(1.0);
  e.velocity_limit.setConstant(1.0);
  e.position_margin.setConstant(0.0);
  CHECK(e.valid());
  // Random commands, some huge, some NaN: each joint's output replayed by hand.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  Vec<double, 3> sent = Vec<double, 3>::Zero();
  for (int k = 0; k < 2000; ++k) {
    Vec<double, 3> c(u(rng), u(rng), u(rng));
    if (k % 97 == 0) c(1) = std::numeric_limits<double>::quiet_NaN();
    if (k % 131 == 0) c(2) = std::numeric_limits<double>::infinity();
    const Vec<double, 3> out = e.apply(c, sent, 1e-3);
    for (int j = 0; j < 3; ++j) {
      const double target = std::isfinite(c(j)) ? c(j) : 0.0;
      const double step = e.rate_limit(j) * 1e-3;
      double expected = target > sent(j) + step ? sent(j) + step : target < sent(j) - step ? sent(j) - step : target;
      expected = expected > e.limit(j) ? e.limit(j) : expected < -e.limit(j) ? -e.limit(j) : expected;
      DOUBLES_EQUAL(expected, out(j), 0.0);
      CHECK(std::abs(out(j)) <= e.limit(j));
      CHECK(std::abs(out(j) - sent(j)) <= step * (1 + 1e-12));
    }
    sent = out;
  }
}

TEST(ControlTask, NoCommandOutsideTheEnvelopeLeavesTheTask) {
  // The controller's own clamp at 100 N m, the envelope at 8 N m and 2000 N m/s:
  // every torque the bus receives (the plant's pending torque) is inside it, the
  // first one (from zero to holding, 10.3 N m on joint 1) rate-limited too.
  Rig rig;
  hal::ControlTask<Bus, Osftde>::Config c = Rig::task_config();
  c.envelope.limit.setConstant(8.0);
  c.envelope.rate_limit.setConstant(2000.0);
  hal::ControlTask<Bus, Osftde> task{rig.bus, rig.controller, rig.trace, c};
  Vec<double, 3> before = Vec<double, 3>::Zero();
  for (int i = 0; i < 300; ++i) {
    task.cycle(i * kNsPerMs, [&](hal::TimeNs) -> const Osftde::References& { return rig.refs; });
    const Vec<double, 3>& sent = rig.bus.pending_torque();
    CHECK(sent.cwiseAbs().maxCoeff() <= 8.0);
    CHECK((sent - before).cwiseAbs().maxCoeff() <= 2.0 + 1e-12);
    before = sent;
  }
  DOUBLES_EQUAL(8.0, rig.bus.pending_torque().cwiseAbs().maxCoeff(), 1e-12);  // holding needs more: at the limit
}

TEST(ControlTask, WithoutAStatedEnvelopeTheTaskDoesNotStart) {
  for (int bad = 0; bad < 10; ++bad) {
    Rig rig;
    hal::ControlTask<Bus, Osftde>::Config c = Rig::task_config();
    if (bad == 0) c.envelope = {};                      // not stated (NaN)
    if (bad == 1) c.envelope.limit(1) = 0.0;            // a zero limit
    if (bad == 2) c.envelope.rate_limit(2) = -1.0;      // a negative rate
    if (bad == 3) c.actuation_delay = 2;                // out of range
    if (bad == 4) c.envelope.position_min(0) = std::numeric_limits<double>::quiet_NaN();  // range not stated
    if (bad == 5) c.envelope.velocity_limit(1) = 0.0;   // a zero velocity limit
    if (bad == 6) c.envelope.position_margin(2) = 100.0;  // the two zones overlap
    if (bad == 7) c.envelope.position_max(0) = -100.0;  // max not above min
    if (bad == 8) c.envelope.force_limit = 0.0;         // a zero force limit
    if (bad == 9) c.envelope.force_limit = std::numeric_limits<double>::quiet_NaN();
    hal::ControlTask<Bus, Osftde> task{rig.bus, rig.controller, rig.trace, c};
    for (int i = 0; i < 3; ++i)
      CHECK(task.cycle(i * kNsPerMs, [&](hal::TimeNs) -> const Osftde::References& { return rig.refs; }).isZero(0.0));
    CHECK(task.mode() == hal::ControlMode::fault);
    CHECK(task.stop_reason() == hal::SafeStopReason::invalid_configuration);
    CHECK_EQUAL(0u, rig.bus.stats().reads);  // the bus was never touched
    CHECK_EQUAL(0u, rig.bus.stats().writes);
    task.reset();  // no way around it
    CHECK(task.mode() == hal::ControlMode::fault);
  }
}
