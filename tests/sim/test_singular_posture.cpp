// Every controller through a singular posture of the 7-DOF arm (issue 12):
// the Panda stretched. With the other joints at q_ready, the smallest singular
// value of the 6 x 7 tool Jacobian falls to zero at q4* = -0.4625 rad (the reach
// is largest there, 1.109 m; inside the Panda's range, q4 <= -0.0698), so a 6-D
// tool pose task loses rank. The references are the forward kinematics of a
// joint path that moves q4 from -1.2 rad through q4* to -0.25 rad and back
// (position and rotation, velocities J q-dot, accelerations J q-ddot + J-dot
// q-dot), so the exact solution passes through the singular posture. OSFTDE,
// OSF, the pseudo-inverse baseline and Gauss with M^-2 cross it with no
// fault, no NaN, no torque beyond the limits, no saturation chatter, a bounded
// error on the way, and recover (the error back to its level away from the
// singularity once the path has left it). Measured figures are in each test.
//
// OSFTDE crosses it with the Panda's stretch schedule of A_bar, the delayed
// forces of damped levels taken from the torque (osftde.hpp, "Damped levels")
// and a damping threshold of 1e-2 (its test below says what each is for);
// the OSF with that threshold too (without it a 110 N m torque step gets
// through at the crossing).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde_generated/nominal_inertia_panda_stretch_schedule.hpp"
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

// Holds the joints the path does not move at q(0); q4 is left to the tasks
// (damped only): a stiffness pulling it back to q4(0) = -1.2 rad turns OSFTDE
// back at q4 = -0.48 rad, before the singular posture, onto another branch of
// the tool pose's inverse kinematics, where the schedule's cells (checked in
// the other joints only +/- 0.05 rad around the path) no longer hold, and it
// diverges (measured: 1.45 m, 4,448 saturated cycles).
NullSpacePosture<double, 7> posture_at_start() {
  NullSpacePosture<double, 7> p;
  p.enabled = true;
  p.rest = q_start();
  p.kp.setConstant(25);
  p.kp(3) = 0;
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
  CHECK_TRUE(c.saturated_cycles < 50);  // no chatter (OSFTDE with F_i(t-L) as computed: 3,470)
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
  cfg.singularity_damping = 1e-2;
  const Crossing c = build_and_cross<C>("osf", cfg);
  // Measured: max 5.5e-5 m, 3.2e-7 m in the last second, torque steps below
  // 0.08 N m, no saturation; conditioning down to 6.0e-9 (damped). With the
  // damping threshold 1e-3 (the default before) it crosses too, but one torque step of
  // 110 N m and 11 saturated cycles get through at the crossing (max 9.6e-4 m).
  check_crossing(c, 1e-3, 1e-6);
  CHECK_TRUE(c.min_conditioning < 1e-6);
  CHECK_EQUAL(0, c.saturated_cycles);
  CHECK_TRUE(c.max_torque_jump < 1.0);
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
  // Measured: max 8.6e-5 m, 3.2e-7 m in the last second, torque steps below
  // 0.5 N m, no saturation (the closed form's pseudo-inverse damps by itself;
  // the Gauss controllers report no conditioning, README "Known limits").
  check_crossing(c, 1e-3, 1e-6);
  CHECK_TRUE(c.max_torque_jump < 5.0);
}


// OSFTDE through the same path. Three things make it cross (each measured
// without the others in this test's setup):
//  - the scheduled A_bar (generated header; cmake/panda_nominal_inertia.cmake):
//    the stability condition fails along the path for any one A_bar of the
//    shape s A(q(0)) that still tracks (energy norm of I - A^-1 A_bar at q4* =
//    4.9 for s = 0.58, 2.0 for 0.3; only s < 0.119 meets it over the whole path,
//    and that arm never reaches the singular posture: 2.6e-3 m error, sigma_min
//    >= 5.1e-3). Constant s = 0.58, 0.26: diverged (1.45-1.48 m);
//  - the delayed forces at damped levels taken as (11) says they are
//    (osftde.hpp, "Damped levels"): with F_i(t-L) kept as computed it diverges
//    (1.56 m, 3,470 saturated cycles), with and without the posture behaviour;
//  - singularity_damping = 1e-2: 5e-3 and 1e-3 diverge (1.56, 1.56 m), 2e-2
//    crosses as 1e-2 does.
TEST(SingularPosture, OsftdeCrossesTheStretchedPandaAndRecovers) {
  using C = OsftdeController<Panda, ToolPositionTask, ToolOrientationTask>;
  C::Config cfg;
  cfg.kinematics = models::panda<double>();
  cfg.schedule = &generated::panda_stretch_schedule;
  cfg.singularity_damping = 1e-2;
  cfg.posture = posture_at_start();
  const Crossing c = build_and_cross<C>("osftde", cfg);
  // Measured: max 3.07e-4 m (at the start, the first step without history),
  // 1.33e-7 m in the last second, largest torque step 12.9 N m (the start),
  // no saturated cycle, conditioning down to 6.7e-9 (damped).
  check_crossing(c, 1e-3, 1e-6);
  CHECK_EQUAL(0, c.saturated_cycles);
  CHECK_TRUE(c.max_torque_jump < 20.0);
}

// The closed form behind "Damped levels" (osftde.hpp): with A_bar = A(q)
// exactly, the posture behaviour on and a measurement whose velocity changed
// by exactly L A^-1 (Gamma(t-L) - H) for a known H, the time-delay estimate is
// H itself, so with the same task accelerations at both steps (q held, no
// velocity gains) the torque changes by exactly H: Gamma(t) - Gamma(t-L) = H,
// at a regular posture (the paper's (11)) and at a damped one. There, with
// F_i(t-L) kept as computed, the change differs from H by the fed-back part of
// the damped force (measured: 3.3 N m at q4 = q4* + 2e-4 against 6.4e-14; 1.2e-14 at q4 = -1).
TEST(SingularPosture, OsftdeEstimatesTheNonlinearitiesExactlyAtADampedPosture) {
  using C = OsftdeController<Panda, ToolPositionTask, ToolOrientationTask>;
  const Panda model = models::panda<double>();
  for (const double q4 : {-1.0, -0.4625 + 2e-4}) {
    Q q = q_start();
    q(3) = q4;
    SpatialKinematics<double, 7> kin;
    forward_kinematics(model, q, kin);
    const Mat<double, 7, 7> inertia = mass_matrix(model, kin);
    const Mat<double, 7, 7> inertia_inverse = inertia.llt().solve(Mat<double, 7, 7>::Identity());
    C::Config cfg;
    cfg.kinematics = model;
    cfg.nominal_inertia_inverse = (inertia_inverse + inertia_inverse.transpose()) / 2;
    cfg.singularity_damping = 1e-2;
    cfg.torque_limit.setConstant(1e6);
    cfg.posture = posture_at_start();
    cfg.posture.kv.setZero();
    for (auto* g : {&std::get<0>(cfg.gains), &std::get<1>(cfg.gains)}) {
      g->kp.setConstant(100);
      g->kv.setZero();
    }
    C controller(cfg);
    C::References refs;  // the tool 1 cm outwards and rotated 0.01 rad about x: both tasks act
    std::get<0>(refs).position = kin.tool_position + Vec<double, 3>(0.01, 0.0, 0.0);
    const Mat<double, 3, 3> turned = kin.tool_rotation * Eigen::AngleAxisd(0.01, Vec<double, 3>::UnitX()).toRotationMatrix();
    std::get<1>(refs).position = rotation_vector<double>(turned);
    JointMeasurement<double, 7> m;
    m.q = q;
    m.qd = (Vec<double, 7>() << 0.1, -0.2, 0.3, 0.1, -0.1, 0.2, -0.3).finished();
    const StepOutput<double, 7> first = controller.step(m, refs);
    const Vec<double, 7> h = (Vec<double, 7>() << 3.0, -20.0, 1.5, 12.0, -0.5, 1.0, 0.2).finished();
    m.qd += cfg.period * (cfg.nominal_inertia_inverse * (first.torque - h));
    const StepOutput<double, 7> second = controller.step(m, refs);
    const double error = (second.torque - first.torque - h).cwiseAbs().maxCoeff();
    std::printf("q4 = %.4f: %s, |Gamma(t) - Gamma(t-L) - H| = %.2e N m (|Gamma| = %.1f N m)\n", q4,
                first.status == StepStatus::singular_task ? "damped" : "not damped", error, first.torque.norm());
    CHECK_TRUE((q4 < -0.9) == (first.status == StepStatus::ok));
    CHECK_TRUE((q4 > -0.5) == (first.status == StepStatus::singular_task));
    CHECK_TRUE(error < 1e-6 * (1.0 + first.torque.norm()));
  }
}

TEST(SingularPosture, ADampingThresholdOutsideZeroToOneIsRefused) {
  // An invalid configuration: every step latches fault_invalid_model, zero torque.
  for (const double threshold : {0.0, 1.0, -1e-3, std::nan("")}) {
    OsftdeController<Panda, ToolPositionTask, ToolOrientationTask>::Config a;
    a.kinematics = models::panda<double>();
    a.schedule = &generated::panda_stretch_schedule;
    a.torque_limit = panda_torque_limit();
    a.singularity_damping = threshold;
    OsftdeController<Panda, ToolPositionTask, ToolOrientationTask> osftde(a);
    OsfController<Panda, ToolPositionTask, ToolOrientationTask>::Config b;
    b.inertia_model = b.nonlinear_model = models::panda<double>();
    b.torque_limit = panda_torque_limit();
    b.singularity_damping = threshold;
    OsfController<Panda, ToolPositionTask, ToolOrientationTask> osf(b);
    JointMeasurement<double, 7> m;
    m.q = q_start();
    m.qd.setZero();
    OsfController<Panda, ToolPositionTask, ToolOrientationTask>::References refs;
    pose_references(models::panda<double>(), 0.0, refs);
    for (int k = 0; k < 2; ++k) {
      const StepOutput<double, 7> x = osftde.step(m, refs), y = osf.step(m, refs);
      CHECK_TRUE(x.status == StepStatus::fault_invalid_model);
      CHECK_TRUE(y.status == StepStatus::fault_invalid_model);
      CHECK_TRUE(x.torque.isZero(0.0) && y.torque.isZero(0.0));
    }
  }
  // The boundary's inside is accepted (the same controllers run).
  OsftdeController<Panda, ToolPositionTask, ToolOrientationTask>::Config a;
  a.kinematics = models::panda<double>();
  a.schedule = &generated::panda_stretch_schedule;
  a.torque_limit = panda_torque_limit();
  a.singularity_damping = 0.5;
  const OsftdeController<Panda, ToolPositionTask, ToolOrientationTask> accepted(a);
  CHECK_TRUE(accepted.nominal_inertia_valid());
}
