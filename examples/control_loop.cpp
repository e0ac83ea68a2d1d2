// The smallest wiring of the firmware: a controller, the control task and a
// bus on the static schedule (hal::run_control_loop). The bus here is the
// in-process one over a simulated plant (sim/); on an arm it is the CANopen
// master (targets/firmware) and nothing else changes. The OSFTDE paper's
// 3-DOF arm holds its end-effector position and turns the end effector by
// 5 deg in 1 s; the run prints the tracking error and the loop's counters.
#include <cmath>
#include <cstdio>

#include "osftde/controllers/osftde.hpp"
#include "osftde/hal/control_loop.hpp"
#include "osftde/hal/trace.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/virtual_clock.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"

int main() {
  using namespace osftde;
  using Arm = PlanarChain<double, 3>;
  using Controller = OsftdeController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
  using Plant = sim::PlanarPlant<double, 3>;
  using Bus = sim::InProcessBus<double, 3, Plant>;

  const Arm arm = paper_3dof_arm<double>();
  const Vec<double, 3> q0(kPi / 6, kPi / 3, kPi / 6);

  // The controller: two tasks, gains of eq. (21), the offline A_bar^-1.
  Controller::Config cc;
  cc.kinematics = arm;
  cc.nominal_inertia_inverse = table_matrix<double, 3>(generated::paper_arm.nominal_inertia_inverse);
  cc.period = 1e-3;
  std::get<0>(cc.gains).kp.setConstant(100.0);  // position [1/s^2]
  std::get<0>(cc.gains).kv.setConstant(20.0);   // [1/s]
  std::get<1>(cc.gains).kp.setConstant(100.0);  // orientation
  std::get<1>(cc.gains).kv.setConstant(20.0);
  cc.torque_limit.setConstant(200.0);
  Controller controller(cc);

  // The plant the bus drives (the true arm, RK4 with 10 sub-steps per period).
  Plant::Config pc;
  pc.model = arm;
  pc.period = 1e-3;
  pc.substeps = 10;
  Plant plant(pc);
  plant.reset(q0);
  Bus bus(plant);

  // The loop's last word on every torque (hal/safety_envelope.hpp): required.
  hal::ControlTask<Bus, Controller>::Config tc;
  tc.envelope.limit.setConstant(200.0);         // [N m]
  tc.envelope.rate_limit.setConstant(2e4);      // [N m/s]
  tc.envelope.position_min.setConstant(-kPi);   // [rad]
  tc.envelope.position_max.setConstant(kPi);
  tc.envelope.velocity_limit.setConstant(2 * kPi);  // [rad/s]
  tc.envelope.position_margin.setConstant(0.1);     // the shield's zone [rad]

  // Control at 1 kHz, supervision at 100 Hz, telemetry at 10 Hz; each with its time budget [ns].
  static constexpr hal::StaticSchedule<3> kSchedule{
      1'000'000, 100, {{{"control", 1, 600'000}, {"supervision", 10, 100'000}, {"telemetry", 100, 200'000}}}};
  static_assert(kSchedule.valid(), "the schedule must fit its tick");

  // References: hold the initial end-effector position, turn by 5 deg (smoothly) over 1 s.
  PlanarKinematics<double, 3> kin;
  forward_kinematics(arm, q0, kin);
  const Vec<double, 3> pose0 = end_effector_pose(kin);  // x, y, phi
  Controller::References refs;
  auto references_at = [&](hal::TimeNs stamp) -> const Controller::References& {
    const double t = std::fmin(static_cast<double>(stamp) * 1e-9, 1.0);
    const double s = t * t * t * (10 - 15 * t + 6 * t * t);  // quintic 0 -> 1
    std::get<0>(refs).position = pose0.head<2>();
    std::get<1>(refs).position(0) = pose0(2) + 5.0 * kPi / 180 * s;
    return refs;
  };
  double max_position_error = 0.0;
  auto after_cycle = [&](const Vec<double, 3>&, const auto&) {
    PlanarKinematics<double, 3> k;
    forward_kinematics(arm, plant.q(), k);
    max_position_error = std::fmax(max_position_error, (end_effector_pose(k).head<2>() - pose0.head<2>()).norm());
    return plant.time() < 2.0;  // false ends the run: the task stops the drives first
  };

  sim::VirtualClock clock;  // virtual time: as fast as the host computes
  hal::RingTrace<64> trace;
  const hal::ControlLoopStats s =
      hal::run_control_loop(clock, bus, controller, kSchedule, tc, 10'000, references_at, after_cycle, trace);
  std::printf("stop reason %s, %llu ticks, %llu overruns; max end-effector deviation %.3e m\n",
              hal::to_string(s.stop_reason), static_cast<unsigned long long>(s.loop.ticks_run),
              static_cast<unsigned long long>(s.loop.overruns), max_position_error);
  return s.stop_reason == hal::SafeStopReason::requested && max_position_error < 1e-3 ? 0 : 1;
}
