// Controllers: exact tracking of the reference accelerations, Proposition 1 in
// simulation, and the defined reaction to bad input.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/LU>

#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"
#include "osftde/sim/planar_plant.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_vec;

namespace {
using Arm3 = PlanarChain<double, 3>;
using Osftde3 = OsftdeController<Arm3, EndEffectorPositionTask, EndEffectorOrientationTask>;
using Osf3 = OsfController<Arm3, EndEffectorPositionTask, EndEffectorOrientationTask>;
using Pinv3 = PseudoInverseController<Arm3, EndEffectorPositionTask, EndEffectorOrientationTask>;

template <typename Gains>
void set_gains(Gains& g, double kp, double kv) {
  std::apply([&](auto&... level) { ((level.kp.setConstant(kp), level.kv.setConstant(kv)), ...); }, g);
}

Mat<double, 3, 3> inertia_at(const Arm3& m, const Vec<double, 3>& q) {
  PlanarKinematics<double, 3> k;
  forward_kinematics(m, q, k);
  return mass_matrix(m, k);
}

const Vec<double, 3> kPosture(30.0 * kPi / 180, 60.0 * kPi / 180, 30.0 * kPi / 180);
}  // namespace

TEST_GROUP(Controllers){};

TEST(Controllers, OsfWithExactModelRealisesEveryReferenceAcceleration) {
  // Six links, three prioritised tasks (2 + 1 + 1 rows): with the exact model,
  // x-ddot_i = x**_i for every task, checked through the plant's forward
  // dynamics (A(q)^-1 (Gamma - b - g)) and J-dot q-dot of the kinematics.
  using Arm6 = PlanarChain<double, 6>;
  using Osf6 = OsfController<Arm6, EndEffectorPositionTask, EndEffectorOrientationTask, JointAngleTask<1>>;
  Arm6 m = uniform_rod_chain<double, 6>(0.3, 1.2);
  m.mass[2] = 2.0;
  sim::PlanarPlant<double, 6>::Config pc;
  pc.model = m;
  const sim::PlanarPlant<double, 6> plant(pc);
  Osf6::Config c{m, m, {}, Vec<double, 6>::Constant(1e6)};
  set_gains(c.gains, 50.0, 10.0);
  Osf6 osf(c);
  std::mt19937 rng(51);
  for (int trial = 0; trial < 20; ++trial) {
    JointMeasurement<double, 6> meas;
    meas.q = random_vec<6>(rng, -1.2, 1.2);
    meas.qd = random_vec<6>(rng, -1.0, 1.0);
    Osf6::References refs;
    std::apply([&](auto&... r) {
      ((r.position.setRandom(), r.velocity.setRandom(), r.acceleration.setRandom()), ...);
    }, refs);
    const auto out = osf.step(meas, refs);
    CHECK(out.status == StepStatus::ok);
    const Vec<double, 6> qdd = plant.forward_dynamics(meas.q, meas.qd, out.torque);
    PlanarTaskContext<double, 6> ctx;
    update_task_context(m, meas.q, meas.qd, true, ctx);
    auto check_level = [&](auto task, const auto& ref, const auto& gains) {
      using T = decltype(task);
      const auto x = T::value(ctx);
      const auto j = T::jacobian(ctx);
      const auto x_star = (ref.acceleration + gains.kv.cwiseProduct(ref.velocity - j * meas.qd) +
                           gains.kp.cwiseProduct(T::error(ref.position, x))).eval();
      const auto xdd = (j * qdd + T::jdot_qdot(ctx)).eval();
      CHECK(max_abs_diff(xdd, x_star) < 1e-8 * (1.0 + x_star.norm()));
    };
    check_level(EndEffectorPositionTask{}, std::get<0>(refs), std::get<0>(c.gains));
    check_level(EndEffectorOrientationTask{}, std::get<1>(refs), std::get<1>(c.gains));
    check_level(JointAngleTask<1>{}, std::get<2>(refs), std::get<2>(c.gains));
  }
}

namespace {
// Holds the paper arm at kPosture for `hold` steps, then runs two copies of
// controller and plant side by side for `steps` periods: one with a sharp
// orientation (lower-priority) acceleration demand, one without. Returns, per
// period, the difference of the end-effector (x, y) accelerations between the
// two (what the lower-priority force did to the higher-priority task) and the
// orientation acceleration of the demanding run.
template <typename Controller>
void lower_priority_response(const Controller& ctrl0, const Arm3& arm, int hold, int steps,
                             std::vector<double>& coupling, std::vector<double>& orientation) {
  sim::PlanarPlant<double, 3>::Config pc;
  pc.model = arm;
  sim::PlanarPlant<double, 3> plant(pc);
  plant.reset(kPosture);
  Controller ctrl = ctrl0;
  PlanarKinematics<double, 3> k;
  forward_kinematics(arm, kPosture, k);
  typename Controller::References refs;
  std::get<0>(refs).position = end_effector_pose(k).head<2>();
  std::get<1>(refs).position(0) = end_effector_pose(k)(2);
  for (int i = 0; i < hold; ++i) plant.step(ctrl.step(plant.measure(), refs).torque);

  auto task_velocity = [&](const sim::PlanarPlant<double, 3>& p) {
    PlanarKinematics<double, 3> kk;
    forward_kinematics(arm, p.q(), kk);
    return Vec<double, 3>(end_effector_jacobian(kk) * p.qd());
  };
  sim::PlanarPlant<double, 3> plant_b = plant;
  Controller ctrl_b = ctrl;
  typename Controller::References refs_b = refs;
  std::get<1>(refs).acceleration(0) = 20.0;  // rad/s^2, the lower-priority demand
  for (int i = 0; i < steps; ++i) {
    const Vec<double, 3> va0 = task_velocity(plant), vb0 = task_velocity(plant_b);
    plant.step(ctrl.step(plant.measure(), refs).torque);
    plant_b.step(ctrl_b.step(plant_b.measure(), refs_b).torque);
    const Vec<double, 3> aa = (task_velocity(plant) - va0) / pc.period;
    const Vec<double, 3> ab = (task_velocity(plant_b) - vb0) / pc.period;
    coupling.push_back((aa - ab).head<2>().norm());
    orientation.push_back(std::abs(aa(2)));
  }
}
}  // namespace

TEST(Controllers, Proposition1LowerPriorityForceDoesNotAccelerateHigherTask) {
  // With a perfect estimate (A_bar = A at the posture, the arm held so H is
  // gravity alone), OSFTDE's orientation force produces no end-effector
  // acceleration; the pseudo-inverse projector, for contrast, does.
  const Arm3 arm = paper_3dof_arm<double>();
  Osftde3::Config c{arm, inertia_at(arm, kPosture).inverse(), 1e-3, {}, Vec<double, 3>::Constant(1e3)};
  set_gains(c.gains, 100.0, 20.0);
  std::vector<double> coupling_tde, ori_tde, coupling_pinv, ori_pinv;
  lower_priority_response(Osftde3(c), arm, 500, 1, coupling_tde, ori_tde);
  lower_priority_response(Pinv3({arm, c.gains, c.torque_limit}), arm, 500, 1, coupling_pinv, ori_pinv);
  CHECK(ori_tde[0] > 15.0);  // the lower-priority task did accelerate
  CHECK(coupling_tde[0] < 1e-4 * ori_tde[0]);
  CHECK(coupling_pinv[0] > 1e-2 * ori_pinv[0]);
}

TEST(Controllers, OsftdeRemovesCouplingOfAWrongNominalInertiaWithinSteps) {
  // With A_bar = D A D, D = diag(1.1, 0.9, 1.05), the projector is not
  // consistent with the true inertia (a uniform scaling would be: it leaves the
  // dynamically consistent inverse unchanged), so the first period after the
  // demand couples; the time-delay estimate then cancels most of it (near
  // dynamic consistency, Remark 1).
  const Arm3 arm = paper_3dof_arm<double>();
  const Mat<double, 3, 3> d = Vec<double, 3>(1.1, 0.9, 1.05).asDiagonal();
  const Mat<double, 3, 3> a_bar = d * inertia_at(arm, kPosture) * d;
  Osftde3::Config c{arm, a_bar.inverse(), 1e-3, {}, Vec<double, 3>::Constant(1e3)};
  set_gains(c.gains, 100.0, 20.0);
  std::vector<double> coupling, ori;
  lower_priority_response(Osftde3(c), arm, 500, 20, coupling, ori);
  CHECK(coupling[0] > 1e-2 * ori[0]);
  CHECK(coupling[19] < 0.05 * coupling[0]);
}

TEST(Controllers, NonFiniteMeasurementLatchesSafeTorqueOff) {
  const Arm3 arm = paper_3dof_arm<double>();
  Osftde3 osftde({arm, inertia_at(arm, kPosture).inverse(), 1e-3, {}, Vec<double, 3>::Constant(50.0)});
  Osf3 osf({arm, arm, {}, Vec<double, 3>::Constant(50.0)});
  Pinv3 pinv({arm, {}, Vec<double, 3>::Constant(50.0)});
  JointMeasurement<double, 3> good;
  good.q = kPosture;
  JointMeasurement<double, 3> bad = good;
  bad.qd(1) = std::numeric_limits<double>::quiet_NaN();
  Osftde3::References refs;
  auto exercise = [&](auto& ctrl) {
    CHECK(ctrl.step(good, refs).status == StepStatus::ok);
    const auto out = ctrl.step(bad, refs);
    CHECK(out.status == StepStatus::fault_invalid_measurement);
    CHECK(out.torque.isZero(0.0));
    const auto latched = ctrl.step(good, refs);  // stays off until reset
    CHECK(latched.status == StepStatus::fault_invalid_measurement);
    CHECK(latched.torque.isZero(0.0));
    ctrl.reset();
    CHECK(ctrl.step(good, refs).status == StepStatus::ok);
  };
  exercise(osftde);
  exercise(osf);
  exercise(pinv);
}

// A controller model whose inertia is not positive definite (here: negative
// link masses and inertias, e.g. a sign error in a parameter file) cannot be
// inverted: the model-based controllers latch fault_invalid_model with zero
// torque instead of commanding the garbage a failed factorisation leaves.
TEST(Controllers, ModelInertiaThatIsNotPositiveDefiniteIsAFault) {
  const Arm3 arm = paper_3dof_arm<double>();
  Arm3 broken = arm;
  for (int i = 0; i < 3; ++i) {
    broken.mass[i] = -broken.mass[i];
    broken.inertia[i] = -broken.inertia[i];
  }
  Osf3 osf({broken, broken, {}, Vec<double, 3>::Constant(50.0)});
  Pinv3 pinv({broken, {}, Vec<double, 3>::Constant(50.0)});
  JointMeasurement<double, 3> m;
  m.q = kPosture;
  Osf3::References refs;
  auto exercise = [&](auto& ctrl) {
    const auto out = ctrl.step(m, refs);
    CHECK(out.status == StepStatus::fault_invalid_model);
    CHECK(is_fault(out.status));
    CHECK(out.torque.isZero(0.0));
    CHECK(ctrl.faulted());
    CHECK(ctrl.step(m, refs).status == StepStatus::fault_invalid_model);  // latched
  };
  exercise(osf);
  exercise(pinv);
  CHECK(std::string(to_string(StepStatus::fault_invalid_model)) == "fault_invalid_model");
}

// OSFTDE's A_bar^-1 is a constant of the configuration (a generated header or
// a parameter file). One that is not an inertia's inverse - indefinite,
// asymmetric, or with a NaN - is refused once at construction; every step then
// latches fault_invalid_model with zero torque, also after reset().
TEST(Controllers, NominalInertiaInverseThatIsNotAnInertiaIsAFault) {
  const Arm3 arm = paper_3dof_arm<double>();
  const Mat<double, 3, 3> good = inertia_at(arm, kPosture).inverse();
  CHECK_TRUE(Osftde3({arm, good, 1e-3, {}, Vec<double, 3>::Constant(50.0)}).nominal_inertia_valid());
  Mat<double, 3, 3> indefinite = good;
  indefinite(2, 2) = -indefinite(2, 2);
  Mat<double, 3, 3> asymmetric = good;
  asymmetric(0, 2) += 1e-3 * good.cwiseAbs().maxCoeff();  // the lower triangle alone is still PD
  Mat<double, 3, 3> with_nan = good;
  with_nan(0, 2) = std::numeric_limits<double>::quiet_NaN();  // upper triangle: the Cholesky factor never reads it
  JointMeasurement<double, 3> m;
  m.q = kPosture;
  Osftde3::References refs;
  for (const Mat<double, 3, 3>& bad : {indefinite, asymmetric, with_nan, Mat<double, 3, 3>::Zero().eval()}) {
    Osftde3 ctrl({arm, bad, 1e-3, {}, Vec<double, 3>::Constant(50.0)});
    CHECK_FALSE(ctrl.nominal_inertia_valid());
    auto out = ctrl.step(m, refs);
    CHECK(out.status == StepStatus::fault_invalid_model);
    CHECK(out.torque.isZero(0.0));
    CHECK_TRUE(ctrl.faulted());
    ctrl.reset();
    out = ctrl.step(m, refs);
    CHECK(out.status == StepStatus::fault_invalid_model);
    CHECK(out.torque.isZero(0.0));
  }
}

TEST(Controllers, NonFiniteReferenceIsAFault) {
  const Arm3 arm = paper_3dof_arm<double>();
  Osf3 osf({arm, arm, {}, Vec<double, 3>::Constant(50.0)});
  JointMeasurement<double, 3> m;
  m.q = kPosture;
  Osf3::References refs;
  std::get<1>(refs).acceleration(0) = std::numeric_limits<double>::infinity();
  const auto out = osf.step(m, refs);
  CHECK(out.status == StepStatus::fault_invalid_reference);
  CHECK(out.torque.isZero(0.0));
}

TEST(Controllers, TorqueIsClampedToItsLimit) {
  const Arm3 arm = paper_3dof_arm<double>();
  const Vec<double, 3> limit(2.0, 1.0, 0.5);
  Osf3::Config c{arm, arm, {}, limit};
  set_gains(c.gains, 1e4, 200.0);
  Osf3 osf(c);
  JointMeasurement<double, 3> m;
  m.q = kPosture;
  Osf3::References refs;
  std::get<0>(refs).position = Vec<double, 2>(1.0, -1.0);  // far away: huge demand
  const auto out = osf.step(m, refs);
  CHECK(out.status == StepStatus::torque_saturated);
  for (int i = 0; i < 3; ++i) CHECK(std::abs(out.torque(i)) <= limit(i));
}

// Torque limits are required configuration: a controller whose Config leaves
// them out (the default: not a number), or states one that is zero, negative
// or not finite, commands nothing; every step latches fault_invalid_model
// with zero torque, also after reset(). Stated, the same controller runs.
TEST(Controllers, ControllerWithoutStatedTorqueLimitsRefusesToRun) {
  const Arm3 arm = paper_3dof_arm<double>();
  const Mat<double, 3, 3> a_inv = inertia_at(arm, kPosture).inverse();
  JointMeasurement<double, 3> m;
  m.q = kPosture;
  Osf3::References refs;
  auto refuses = [&](auto&& ctrl) {
    for (int k = 0; k < 2; ++k) {
      const auto out = ctrl.step(m, refs);
      CHECK(out.status == StepStatus::fault_invalid_model);
      CHECK(out.torque.isZero(0.0));
      ctrl.reset();
    }
  };
  Osftde3::Config osftde;
  osftde.kinematics = arm;
  osftde.nominal_inertia_inverse = a_inv;
  CHECK_FALSE(all_finite(osftde.torque_limit));  // the default states nothing
  Osf3::Config osf{arm, arm, {}, {}};
  osf.torque_limit = Osftde3::Config{}.torque_limit;
  Pinv3::Config pinv{arm, {}, Osftde3::Config{}.torque_limit};
  refuses(Osftde3(osftde));
  refuses(Osf3(osf));
  refuses(Pinv3(pinv));
  for (const Vec<double, 3>& bad : {Vec<double, 3>(50.0, 0.0, 50.0), Vec<double, 3>(50.0, -1.0, 50.0),
                                    Vec<double, 3>(50.0, 50.0, std::numeric_limits<double>::infinity())}) {
    osftde.torque_limit = bad;
    refuses(Osftde3(osftde));
  }
  osftde.torque_limit.setConstant(50.0);
  CHECK(Osftde3(osftde).step(m, refs).status == StepStatus::ok);
  osf.torque_limit.setConstant(50.0);
  CHECK(Osf3(osf).step(m, refs).status == StepStatus::ok);
}

TEST(Controllers, SingularPostureGivesBoundedTorque) {
  // Arm stretched (q1 = q2 = 0): the end-effector task loses its radial
  // direction. Every controller returns finite torque within limits and says so.
  const Arm3 arm = paper_3dof_arm<double>();
  const Vec<double, 3> limit = Vec<double, 3>::Constant(40.0);
  Osftde3::Config tc{arm, inertia_at(arm, kPosture).inverse(), 1e-3, {}, limit};
  set_gains(tc.gains, 100.0, 20.0);
  Osftde3 osftde(tc);
  Osf3 osf({arm, arm, tc.gains, limit});
  Pinv3 pinv({arm, tc.gains, limit});
  JointMeasurement<double, 3> m;
  m.q = Vec<double, 3>(0.5, 0.0, 0.0);
  Osftde3::References refs;
  std::get<0>(refs).position = Vec<double, 2>(1.2, 0.9);  // pulled along the lost direction
  std::get<1>(refs).position(0) = 0.6;
  auto exercise = [&](auto& ctrl) {
    for (int i = 0; i < 3; ++i) {
      const auto out = ctrl.step(m, refs);
      CHECK(!is_fault(out.status));
      CHECK(out.status != StepStatus::ok);  // singular_task or torque_saturated
      CHECK(out.torque.allFinite());
      CHECK((out.torque.cwiseAbs().array() <= limit.array()).all());
    }
  };
  exercise(osftde);
  exercise(osf);
  exercise(pinv);
}

TEST(Controllers, FloatInstantiationAgreesWithDouble) {
  using ArmF = PlanarChain<float, 3>;
  using OsftdeF = OsftdeController<ArmF, EndEffectorPositionTask, EndEffectorOrientationTask>;
  const Arm3 arm = paper_3dof_arm<double>();
  const ArmF arm_f = paper_3dof_arm<float>();
  const Mat<double, 3, 3> a_inv = inertia_at(arm, kPosture).inverse();
  Osftde3::Config cd{arm, a_inv, 1e-3, {}, Vec<double, 3>::Constant(1e3)};
  set_gains(cd.gains, 100.0, 20.0);
  OsftdeF::Config cf{arm_f, a_inv.cast<float>(), 1e-3f, {}, Vec<float, 3>::Constant(1e3f)};
  set_gains(cf.gains, 100.0f, 20.0f);
  Osftde3 d(cd);
  OsftdeF f(cf);
  Osftde3::References rd;
  OsftdeF::References rf;
  std::get<0>(rd).position = Vec<double, 2>(0.2, 1.15);
  std::get<0>(rf).position = std::get<0>(rd).position.cast<float>();
  JointMeasurement<double, 3> md;
  md.q = kPosture;
  for (int step = 0; step < 3; ++step) {
    md.qd = Vec<double, 3>(0.01 * step, -0.02 * step, 0.015 * step);
    JointMeasurement<float, 3> mf;
    mf.q = md.q.cast<float>();
    mf.qd = md.qd.cast<float>();
    const auto od = d.step(md, rd);
    const auto of = f.step(mf, rf);
    CHECK(max_abs_diff(od.torque, of.torque.cast<double>()) < 1e-3 * (1.0 + od.torque.norm()));
  }
}
