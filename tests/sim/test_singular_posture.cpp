// Every controller through a singular posture of the 7-DOF arm (issue 12):
// the Panda stretched. With the other joints at q_ready, the smallest singular
// value of the 6 x 7 tool Jacobian falls to zero at q4* = -0.4625 rad (the reach
// is largest there, 1.109 m; inside the Panda's range, q4 <= -0.0698), so a 6-D
// tool pose task loses rank. The references are the forward kinematics of a
// joint path that moves q4 from -1.2 rad through q4* to -0.25 rad and back
// (position and rotation, velocities J q-dot, accelerations J q-ddot + J-dot
// q-dot), so the exact solution passes through the singular posture. OSF, the
// pseudo-inverse baseline and Gauss with M^-2 (exact models) cross it with no
// fault, no NaN, no torque beyond the limits, no saturation chatter, a bounded
// error on the way, and recover (the error back to its level away from the
// singularity once the path has left it). Measured figures are in each test.
//
// OSFTDE does NOT cross it (README "Known limits"): with A_bar = 0.58 A(q(0))
// (or 1.0, or 0.3; with and without the posture behaviour) it tracks to 1e-4 m
// up to t = 1.5 s, then, approaching q4*, its estimate loop goes unstable:
// 1.49 m error, 5,449 saturated cycles, torque steps of 174 N m (2 x 87, bang-
// bang). The damping of the task inertia (1e-6 of its trace) is too weak for
// the time-delay loop there; so it is not asserted here.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/SVD>

#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/planar_plant.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;

namespace {

using Panda = SpatialChain<double, 7>;
using Q = Vec<double, 7>;
constexpr double kPeriod = 1e-3;
constexpr double kQ4Start = -1.2, kQ4Far = -0.25;
constexpr double kHold = 0.5, kMove = 2.0;  // hold, out, hold, back, hold 1.5 s
constexpr double kEnd = 3 * kHold + 2 * kMove + 1.0;

Q q_start() {
  Q q;
  q << 0.0, -kPi / 4, 0.0, kQ4Start, 0.0, kPi / 2, kPi / 4;
  return q;
}

// q4(t): quintic smoothstep out and back (zero velocity and acceleration at both ends).
void joint_path(double t, Q& q, Q& qd, Q& qdd) {
  q = q_start();
  qd.setZero();
  qdd.setZero();
  double s = 0, ds = 0, dds = 0;  // progress from kQ4Start (0) to kQ4Far (1)
  auto quintic = [&](double u, double sign) {
    s = u * u * u * (10 - 15 * u + 6 * u * u);
    ds = sign * 30 * u * u * (1 - u) * (1 - u) / kMove;
    dds = 60 * u * (1 - u) * (1 - 2 * u) / (kMove * kMove);
  };
  if (t < kHold) {
  } else if (t < kHold + kMove) {
    quintic((t - kHold) / kMove, 1.0);
  } else if (t < 2 * kHold + kMove) {
    s = 1;
  } else if (t < 2 * kHold + 2 * kMove) {
    quintic((t - 2 * kHold - kMove) / kMove, 1.0);
    s = 1 - s;
    ds = -ds;
    dds = -dds;
  }
  q(3) = kQ4Start + (kQ4Far - kQ4Start) * s;
  qd(3) = (kQ4Far - kQ4Start) * ds;
  qdd(3) = (kQ4Far - kQ4Start) * dds;
}

// The tool pose references of the path: the forward kinematics, J q-dot and J q-ddot + J-dot q-dot.
template <typename Refs>
void pose_references(const Panda& model, double t, Refs& refs) {
  Q q, qd, qdd;
  joint_path(t, q, qd, qdd);
  SpatialKinematics<double, 7> kin;
  forward_kinematics(model, q, kin);
  const Mat<double, 6, 7> j = tool_jacobian(model, kin);
  const Vec<double, 6> v = j * qd;
  const Vec<double, 6> a = j * qdd + tool_jdot_qdot(model, kin, qd);
  std::get<0>(refs).position = kin.tool_position;
  std::get<0>(refs).velocity = v.head<3>();
  std::get<0>(refs).acceleration = a.head<3>();
  std::get<1>(refs).position = rotation_vector(kin.tool_rotation);
  std::get<1>(refs).velocity = v.tail<3>();
  std::get<1>(refs).acceleration = a.tail<3>();
}

Vec<double, 7> panda_torque_limit() { return (Vec<double, 7>() << 87, 87, 87, 87, 12, 12, 12).finished(); }

template <typename Gains>
void set_pose_gains(Gains& g) {
  for (auto* p : {&std::get<0>(g), &std::get<1>(g)}) {
    p->kp.setConstant(100);
    p->kv.setConstant(20);
  }
}

NullSpacePosture<double, 7> posture_at_start() {
  NullSpacePosture<double, 7> p;
  p.enabled = true;
  p.rest = q_start();
  p.kp.setConstant(25);
  p.kv.setConstant(10);
  return p;
}

struct Crossing {
  bool fault = false, finite = true, within_limits = true;
  double max_position_error = 0;   // [m] over the whole run
  double max_angle_error = 0;      // [rad]
  double error_away = 0;           // [m] largest position error while sigma_min > 0.05 on the way out
  double final_error = 0;          // [m] largest position error over the last second (path at rest)
  double max_torque_jump = 0;      // [N m] largest cycle-to-cycle change of any joint's torque
  double min_conditioning = 1;     // the controller's telemetry
  double min_sigma_passed = 1e9;   // smallest sigma_min of the plant's 6 x 7 Jacobian along the run
  int saturated_cycles = 0;
};

template <typename Controller>
Crossing cross(Controller& controller, const Panda& truth) {
  sim::SpatialPlant<double, 7>::Config pc;
  pc.model = truth;
  sim::SpatialPlant<double, 7> plant(pc);
  plant.reset(q_start());
  sim::InProcessBus<double, 7, sim::SpatialPlant<double, 7>> bus(plant);
  typename Controller::References refs;
  hal::JointSample<double, 7> sample;
  SpatialKinematics<double, 7> kin;
  Crossing c;
  Vec<double, 7> previous = Vec<double, 7>::Zero();
  const Vec<double, 7> limit = panda_torque_limit();
  const int cycles = static_cast<int>(std::lround(kEnd / kPeriod));
  double sigma = 1.0;
  for (int k = 0; k < cycles; ++k) {
    const double t = k * kPeriod;
    CHECK_TRUE(bus.read(sample) == hal::BusResult::ok);
    pose_references(truth, t, refs);
    const StepOutput<double, 7> out = controller.step(sample.joints, refs);
    c.fault = c.fault || is_fault(out.status);
    c.finite = c.finite && out.torque.allFinite();
    c.within_limits = c.within_limits && (out.torque.cwiseAbs().array() <= limit.array()).all();
    c.saturated_cycles += out.status == StepStatus::torque_saturated;
    c.min_conditioning = std::min(c.min_conditioning, double(out.conditioning));
    if (k > 0) c.max_torque_jump = std::max(c.max_torque_jump, (out.torque - previous).cwiseAbs().maxCoeff());
    previous = out.torque;
    bus.write(out.torque);

    forward_kinematics(truth, plant.q(), kin);
    const double e = (kin.tool_position - std::get<0>(refs).position).norm();
    c.max_position_error = std::max(c.max_position_error, e);
    c.max_angle_error = std::max(
        c.max_angle_error,
        ToolOrientationTask::error<double>(std::get<1>(refs).position, rotation_vector(kin.tool_rotation)).norm());
    // The plant's sigma_min every 10 cycles (an SVD per cycle would double this test's time).
    if (k % 10 == 0) {
      sigma = Eigen::JacobiSVD<Mat<double, 6, 7>>(tool_jacobian(truth, kin)).singularValues()(5);
      c.min_sigma_passed = std::min(c.min_sigma_passed, sigma);
    }
    if (t < kHold + kMove && sigma > 0.05) c.error_away = std::max(c.error_away, e);
    if (t > kEnd - 1.0) c.final_error = std::max(c.final_error, e);
  }
  return c;
}

void report(const char* name, const Crossing& c);

// The controller with the test's limits and gains, through the path.
template <typename Controller>
Crossing build_and_cross(const char* name, typename Controller::Config cfg) {
  cfg.torque_limit = panda_torque_limit();
  set_pose_gains(cfg.gains);
  Controller controller(cfg);
  const Crossing c = cross(controller, models::panda<double>());
  report(name, c);
  return c;
}

void report(const char* name, const Crossing& c) {
  std::printf(
      "%-14s max error %.2e m / %.2e rad, away from it %.2e m, last second %.2e m, largest torque step %.2f N m, "
      "saturated %d cycles, conditioning >= %.1e, plant's sigma_min >= %.1e\n",
      name, c.max_position_error, c.max_angle_error, c.error_away, c.final_error, c.max_torque_jump,
      c.saturated_cycles, c.min_conditioning, c.min_sigma_passed);
}

void check_crossing(const Crossing& c, double bound_pass, double bound_final) {
  CHECK_FALSE(c.fault);
  CHECK_TRUE(c.finite);
  CHECK_TRUE(c.within_limits);
  CHECK_TRUE(c.min_sigma_passed < 2e-3);  // (sampled every 10 cycles) the arm did go through (close to) the singular posture
  CHECK_TRUE(c.max_position_error < bound_pass);
  CHECK_TRUE(c.final_error < bound_final);
  CHECK_TRUE(c.saturated_cycles < 50);  // no chatter (OSFTDE here: 5,449)
}

}  // namespace

TEST_GROUP(SingularPosture){};

TEST(SingularPosture, PathThroughTheStretchedPandaReallyIsSingular) {
  // Independent of the controllers: the path's sigma_min (SVD) goes through
  // zero between q4 = -0.47 and -0.46, and is > 0.05 at both ends.
  const Panda m = models::panda<double>();
  SpatialKinematics<double, 7> kin;
  auto sigma_at = [&](double q4) {
    Q q = q_start();
    q(3) = q4;
    forward_kinematics(m, q, kin);
    return Eigen::JacobiSVD<Mat<double, 6, 7>>(tool_jacobian(m, kin)).singularValues()(5);
  };
  double smallest = 1e9, at = 0;
  for (double q4 = kQ4Start; q4 <= kQ4Far; q4 += 1e-4) {
    const double s = sigma_at(q4);
    if (s < smallest) smallest = s, at = q4;
  }
  CHECK_TRUE(smallest < 1e-4);
  CHECK_TRUE(at > -0.47 && at < -0.46);
  CHECK_TRUE(sigma_at(kQ4Start) > 0.05);
  CHECK_TRUE(sigma_at(kQ4Far) > 0.02);
}

TEST(SingularPosture, OsfCrossesTheStretchedPandaAndRecovers) {
  using C = OsfController<Panda, ToolPositionTask, ToolOrientationTask>;
  C::Config cfg;
  cfg.inertia_model = models::panda<double>();
  cfg.nonlinear_model = cfg.inertia_model;
  cfg.posture = posture_at_start();
  const Crossing c = build_and_cross<C>("osf", cfg);
  // Measured: max 1.15e-3 m, 4.6e-5 m away from q4*, 3.2e-7 m in the last
  // second; conditioning down to 3.6e-8 (damped). At the crossing one torque
  // step of 95.5 N m and 11 saturated cycles: the damping lets a spike through
  // (in the loop the envelope's rate limit caps it; README "Known limits").
  check_crossing(c, 5e-3, 1e-6);
  CHECK_TRUE(c.min_conditioning < 1e-6);
}

TEST(SingularPosture, PseudoInverseCrossesTheStretchedPandaAndRecovers) {
  using C = PseudoInverseController<Panda, ToolPositionTask, ToolOrientationTask>;
  C::Config cfg;
  cfg.model = models::panda<double>();
  const Crossing c = build_and_cross<C>("pseudo_inverse", cfg);
  // Measured: max 4.4e-3 m, 9.7e-4 m away from q4* (its level: no dynamics
  // model, no posture behaviour), 1.9e-3 m in the last second; torque steps
  // below 0.03 N m.
  check_crossing(c, 1e-2, 3e-3);
}

TEST(SingularPosture, GaussCrossesTheStretchedPandaAndRecovers) {
  using C = GaussController<Panda, ToolPositionTask, ToolOrientationTask>;
  C::Config cfg;
  cfg.model = models::panda<double>();
  cfg.metric = GaussMetric::inverse_inertia_squared;
  cfg.posture = posture_at_start();
  const Crossing c = build_and_cross<C>("gauss_m2", cfg);
  // Measured: max 7.3e-5 m, 3.2e-7 m in the last second, torque steps below
  // 0.6 N m, no saturation (the closed form's pseudo-inverse damps by itself;
  // the Gauss controllers report no conditioning, README "Known limits").
  check_crossing(c, 1e-3, 1e-6);
  CHECK_TRUE(c.max_torque_jump < 5.0);
}

