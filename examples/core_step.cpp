// The core alone: the Franka Panda's model, a task stack (tool position, then
// tool orientation, then a null-space posture), an OsftdeController built
// from its Config, and one step(). No allocation, no exceptions, no OS.
#include <cstdio>

#include "osftde/controllers/osftde.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde_generated/nominal_inertia_panda.hpp"  // A_bar^-1, designed at build time

int main() {
  using namespace osftde;
  using Arm = SpatialChain<double, 7>;
  using Controller = OsftdeController<Arm, ToolPositionTask, ToolOrientationTask>;

  Controller::Config config;
  config.kinematics = models::panda<double>();  // geometry only: OSFTDE reads no masses
  // The constant nominal inertia, chosen and inverted offline by
  // targets/nominal_inertia_tool (cmake/panda_nominal_inertia.cmake).
  config.nominal_inertia_inverse = table_matrix<double, 7>(generated::panda.nominal_inertia_inverse);
  config.period = 1e-3;  // L [s]
  for (auto* g : {&std::get<0>(config.gains), &std::get<1>(config.gains)}) {
    g->kp.setConstant(100.0);  // K_p [1/s^2], eq. (21)
    g->kv.setConstant(20.0);   // K_v [1/s]
  }
  config.torque_limit << 87, 87, 87, 87, 12, 12, 12;  // [N m], required
  const Vec<double, 7> q_rest = (Vec<double, 7>() << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4).finished();
  config.posture.enabled = true;
  config.posture.rest = q_rest;
  config.posture.kp.setConstant(25.0);
  config.posture.kv.setConstant(10.0);
  Controller controller(config);

  // The arm at rest; hold the tool pose of q_rest, 1 cm higher.
  JointMeasurement<double, 7> m;
  m.q = q_rest;
  m.qd.setZero();
  SpatialKinematics<double, 7> kin;
  forward_kinematics(config.kinematics, q_rest, kin);
  Controller::References refs;
  std::get<0>(refs).position = kin.tool_position + Vec<double, 3>(0, 0, 0.01);
  std::get<1>(refs).position = rotation_vector(kin.tool_rotation);

  // The first step after construction (or reset()) has no history: the
  // time-delay estimate of gravity and the other nonlinearities starts at
  // the second step, one period later. In the loop, step once per period.
  const StepOutput<double, 7> out = controller.step(m, refs);
  std::printf("status %s, torque [N m]:", to_string(out.status));
  for (int j = 0; j < 7; ++j) std::printf(" %.3f", out.torque(j));
  std::printf("\n");
  return is_fault(out.status) ? 1 : 0;
}
