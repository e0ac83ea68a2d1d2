// The paper's 3-DOF arm with OSFTDE as the closed-loop tests set it up:
// kPaperArmQ0, the controller's Config, the
// task references that hold (or offset) the pose, a joint measurement, and a
// loop envelope far from anything these tests command.
#pragma once

#include <Eigen/LU>

#include "osftde/controllers/osftde.hpp"
#include "osftde/hal/safety_envelope.hpp"

namespace osftde::test {

using PaperArm = PlanarChain<double, 3>;
using PaperArmOsftde = OsftdeController<PaperArm, EndEffectorPositionTask, EndEffectorOrientationTask>;
inline const Vec<double, 3> kPaperArmQ0(0.5, 1.0, 0.5);

// OSFTDE on the exact kinematics, A_bar = a_bar_scale A(kPaperArmQ0), L = 1 ms,
// K_P = 100, K_D = 20 on both tasks, every joint clamped at torque_limit.
inline PaperArmOsftde::Config paper_arm_osftde_config(double torque_limit = 1e3, double a_bar_scale = 1.0) {
  const PaperArm arm = paper_3dof_arm<double>();
  PlanarKinematics<double, 3> k;
  forward_kinematics(arm, kPaperArmQ0, k);
  PaperArmOsftde::Config c{arm, (mass_matrix(arm, k).inverse() / a_bar_scale).eval(), 1e-3, {},
                           Vec<double, 3>::Constant(torque_limit)};
  std::get<0>(c.gains).kp.setConstant(100.0);
  std::get<0>(c.gains).kv.setConstant(20.0);
  std::get<1>(c.gains).kp.setConstant(100.0);
  std::get<1>(c.gains).kv.setConstant(20.0);
  return c;
}

// The task references that hold the pose at q, offset by `dx` (x and y) and `dphi`.
inline PaperArmOsftde::References paper_arm_hold_at(const Vec<double, 3>& q, double dx = 0, double dphi = 0) {
  PlanarKinematics<double, 3> k;
  forward_kinematics(paper_3dof_arm<double>(), q, k);
  PaperArmOsftde::References r;
  std::get<0>(r).position = end_effector_pose(k).head<2>() + Vec<double, 2>::Constant(dx);
  std::get<1>(r).position(0) = end_effector_pose(k)(2) + dphi;
  return r;
}

inline JointMeasurement<double, 3> joint_measurement(const Vec<double, 3>& q,
                                                     const Vec<double, 3>& qd = Vec<double, 3>::Zero()) {
  JointMeasurement<double, 3> m;
  m.q = q;
  m.qd = qd;
  return m;
}

// The loop's envelope (required by the control task): 1e3 N m, 1e7 N m/s,
// +/-100 rad, 1e3 rad/s, a 0.1 rad shield zone.
inline hal::SafetyEnvelope<double, 3> paper_arm_wide_envelope() {
  hal::SafetyEnvelope<double, 3> e;
  e.limit.setConstant(1e3);
  e.rate_limit.setConstant(1e7);
  e.position_min.setConstant(-100.0);
  e.position_max.setConstant(100.0);
  e.velocity_limit.setConstant(1e3);
  e.position_margin.setConstant(0.1);
  return e;
}

}  // namespace osftde::test
