// The contact controllers of issue 14, each against an independent computation:
//  - Gauss impedance and hybrid control: the controller's torque against the
//    general law of Theorem 1, u = u1 + S (A M^-1 S)^+ (b - A M^-1 (F + u1)),
//    built here by hand (the paper's A = M_d J, b of (35); the constraint
//    A_phi = n^T J stacked with the in-plane rows) with a JacobiSVD
//    pseudo-inverse and the contact force of (34) in F; and the result on the
//    model: the target impedance (35) met; the constrained dynamics (a KKT
//    solve) giving F_C = F_d along n and A_phi q-ddot = b_phi.
//  - The paper's printed laws, to document their omission: (40) without
//    J^T F_C misses (35); (46) exerts no force.
//  - OSFTDE impedance / implicit force: one step with the exact time-delay
//    estimate on the nominal model A_bar q-ddot + H = Gamma with a known contact
//    force in H; the achieved x-ddot meets (19) (or (24), or (21) unsensed).
//  - The overactuated law: D u = M b + C + G, and u equals the closed-form
//    weighted pseudo-inverse (the paper's D^+ form for N = I, u1 = 0).
//  - Faults: an invalid or NaN wrench, settings a task cannot take.
#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/overactuated.hpp"
#include "osftde/models/panda.hpp"
#include "gauss_test_state.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::kMetrics;
using osftde::test::measurement_of;
using osftde::test::position_gains;
using osftde::test::some_tool_reference;
using osftde::test::max_abs_diff;
using osftde::test::PandaState;
using osftde::test::random_spd;
using osftde::test::random_vec;

namespace {
using PandaGauss = GaussController<SpatialChain<double, 7>, ToolPositionTask>;
using PandaOsftde = OsftdeController<SpatialChain<double, 7>, ToolPositionTask>;
using Overactuated = OveractuatedController<PlanarChain<double, 2>, 4>;
using Dyn = Eigen::MatrixXd;
using DynVec = Eigen::VectorXd;

constexpr double kTorqueLimit = 1e6;  // the controllers' limit here: the laws, unclamped (also tau_max of the metric)

// N^-1/2 of each metric, computed here (not with metric_inverse_sqrt).
Dyn metric_s(GaussMetric metric, const Mat<double, 7, 7>& inertia) {
  switch (metric) {
    case GaussMetric::inverse_inertia_squared: return inertia;
    case GaussMetric::inverse_inertia: {
      const Dyn m = inertia;
      Eigen::SelfAdjointEigenSolver<Dyn> eig(m);
      return eig.eigenvectors() * eig.eigenvalues().cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();
    }
    case GaussMetric::identity: return Dyn::Identity(7, 7);
    case GaussMetric::inverse_torque_limit: return Dyn::Identity(7, 7) * std::sqrt(kTorqueLimit);
  }
  return Dyn::Identity(7, 7);
}

// Theorem 1 (6) with u1 (12), the pseudo-inverse by SVD (minimum-norm least squares).
DynVec theorem1(const Dyn& a, const DynVec& b, const Dyn& inertia, const DynVec& f, const Dyn& s, const DynVec& u1) {
  const Dyn minv = inertia.inverse();
  const Dyn x = a * minv * s;
  Eigen::JacobiSVD<Dyn> svd(x, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return u1 + s * svd.solve(DynVec(b - a * minv * (f + u1)));
}

Vec<double, 3> unit(const Vec<double, 3>& v) { return v / v.norm(); }

TargetImpedance<double, 3> some_impedance(std::mt19937& rng) {
  TargetImpedance<double, 3> z;
  z.inertia = random_spd<3>(rng, 0.5);
  z.damping = random_spd<3>(rng, 5.0);
  z.stiffness = random_spd<3>(rng, 50.0) * 10.0;
  return z;
}

WrenchMeasurement<double> some_wrench(std::mt19937& rng) {
  WrenchMeasurement<double> w;
  w.force = random_vec<3>(rng, -20.0, 20.0);
  w.moment = random_vec<3>(rng, -2.0, 2.0);
  w.valid = true;
  return w;
}

PandaGauss::Config gauss_config(GaussMetric metric) {
  PandaGauss::Config c;
  c.model = models::panda<double>();
  c.metric = metric;
  std::get<0>(c.gains) = position_gains();
  c.torque_limit.setConstant(kTorqueLimit);
  return c;
}
}  // namespace

TEST_GROUP(ContactControllers){};

// Impedance (35)-(42): the controller against Theorem 1 with the paper's
// A = M_d J, b = M_d x-ddot_d + D_d (x-dot_d - J q-dot) + P_d (x_d - f(q)) - F_C
// - M_d J-dot q-dot (35), F = -(C + G + J^T F_C) (34), u1 = C + G + J^T F_C,
// for every metric; then the target impedance (35) on the model with contact.
TEST(ContactControllers, GaussImpedanceIsTheorem1WithTheContactForceAndMeetsEq35) {
  std::mt19937 rng(1401);
  for (GaussMetric metric : kMetrics) {
    for (int trial = 0; trial < 3; ++trial) {
      PandaState s(rng);
      PandaGauss::Config c = gauss_config(metric);
      auto& ia = std::get<0>(c.interaction);
      ia.mode = TaskMode::impedance;
      ia.impedance = some_impedance(rng);
      PandaGauss ctrl(c);
      const TaskReference<double, 3> r = some_tool_reference(rng, s);
      const WrenchMeasurement<double> w = some_wrench(rng);
      const auto out = ctrl.step(measurement_of(s), std::make_tuple(r), w);
      CHECK(out.status == StepStatus::ok);

      const Vec<double, 3> f_c = s.kin.tool_rotation * w.force;  // sensor = tool frame: into the base frame
      const Mat<double, 3, 7> j = s.jacobian.topRows<3>();
      const Vec<double, 3> x = s.kin.tool_position, xd = j * s.qd;
      const auto& z = ia.impedance;
      const Vec<double, 3> b = z.inertia * r.acceleration + z.damping * (r.velocity - xd) +
                               z.stiffness * (r.position - x) - f_c - z.inertia * s.jdot_qdot.head<3>();  // (35)
      const DynVec contact = j.transpose() * f_c;
      const DynVec u1 = s.c_plus_g + contact;
      const DynVec u = theorem1(z.inertia * j, b, s.inertia, -u1, metric_s(metric, s.inertia), u1);
      CHECK_TRUE(max_abs_diff(out.torque, u) < 1e-8 * (1.0 + u.cwiseAbs().maxCoeff()));

      // On the model with contact (34): M q-ddot = u - C - G - J^T F_C.
      const Vec<double, 7> qdd = s.inertia_inverse * (out.torque - s.c_plus_g - j.transpose() * f_c);
      const Vec<double, 3> xdd = j * qdd + s.jdot_qdot.head<3>();
      const Vec<double, 3> lhs =
          z.inertia * (r.acceleration - xdd) + z.damping * (r.velocity - xd) + z.stiffness * (r.position - x);
      CHECK_TRUE(max_abs_diff(lhs, f_c) < 1e-7 * (1.0 + f_c.norm()));
    }
  }
}

// Gauss with the implicit force reference (24)-(25) (OSFTDE paper) in (30),
// the measured F_C in the model as for impedance: on the model with contact
// (34) the arm achieves Lambda_d (x-ddot_d - x-ddot) + B_d (x-dot_d - x-dot) =
// F_C - F_d for every metric; with a normal n, that along n and (19) across it.
TEST(ContactControllers, GaussImplicitForceAchievesEq24OnTheModelWithContact) {
  std::mt19937 rng(1411);
  for (GaussMetric metric : kMetrics) {
    for (bool with_normal : {false, true}) {
      PandaState s(rng);
      PandaGauss::Config c = gauss_config(metric);
      auto& ia = std::get<0>(c.interaction);
      ia.mode = TaskMode::implicit_force;
      ia.impedance = some_impedance(rng);
      ia.desired_force = Vec<double, 3>(1.0, -2.0, -10.0);
      const Vec<double, 3> n = Vec<double, 3>(0.1, 0.3, -1.0).normalized();
      if (with_normal) ia.constraint_normal = n;
      PandaGauss ctrl(c);
      const TaskReference<double, 3> r = some_tool_reference(rng, s);
      const WrenchMeasurement<double> w = some_wrench(rng);
      const auto out = ctrl.step(measurement_of(s), std::make_tuple(r), w);
      CHECK(out.status == StepStatus::ok);
      const Vec<double, 3> f_c = s.kin.tool_rotation * w.force;
      const Mat<double, 3, 7> j = s.jacobian.topRows<3>();
      const Vec<double, 3> x = s.kin.tool_position, xd = j * s.qd;
      const Vec<double, 7> qdd = s.inertia_inverse * (out.torque - s.c_plus_g - j.transpose() * f_c);  // (34)
      const Vec<double, 3> xdd = j * qdd + s.jdot_qdot.head<3>();
      const auto& z = ia.impedance;
      const Vec<double, 3> eq24 = z.inertia * (r.acceleration - xdd) + z.damping * (r.velocity - xd) -
                                  (f_c - ia.desired_force);  // 0 where (24) holds
      if (!with_normal) {
        CHECK_TRUE(eq24.norm() < 1e-7 * (1.0 + f_c.norm()));
      } else {
        // Accelerations: n^T x-ddot from (24), the rest from (20) (the laws are x** = a_d + Lambda^-1 (...)).
        const Vec<double, 3> x24 = r.acceleration + z.inertia.inverse() * (z.damping * (r.velocity - xd) +
                                                                           ia.desired_force - f_c);
        const Vec<double, 3> x20 = r.acceleration + z.inertia.inverse() * (z.damping * (r.velocity - xd) +
                                                                           z.stiffness * (r.position - x) - f_c);
        const Vec<double, 3> expected = n * n.dot(x24) + (x20 - n * n.dot(x20));
        CHECK_TRUE(max_abs_diff(xdd, expected) < 1e-7 * (1.0 + expected.norm()));
      }
    }
  }
}

// The paper's closed form (40), with F = -(C + G): on the model with contact
// it misses (35) by M_d J M^-1 J^T F_C (the omission gauss.hpp documents).
TEST(ContactControllers, PaperImpedanceLawWithoutJtFcMissesEq35) {
  std::mt19937 rng(1402);
  PandaState s(rng);
  const TargetImpedance<double, 3> z = some_impedance(rng);
  const TaskReference<double, 3> r = some_tool_reference(rng, s);
  const Vec<double, 3> f_c(5.0, -3.0, -10.0);
  const Mat<double, 3, 7> j = s.jacobian.topRows<3>();
  const Vec<double, 3> x = s.kin.tool_position, xd = j * s.qd;
  const Vec<double, 3> b = z.inertia * (r.acceleration - s.jdot_qdot.head<3>()) + z.damping * (r.velocity - xd) +
                           z.stiffness * (r.position - x) - f_c;
  Vec<double, 7> u;
  impedance_control_law_kinematic<double, 7, 3>(s.inertia, s.inertia_inverse, j, z.inertia, b,
                                                Vec<double, 7>::Zero(), s.c_plus_g, u);  // (40) as printed
  const Vec<double, 7> qdd = s.inertia_inverse * (u - s.c_plus_g - j.transpose() * f_c);
  const Vec<double, 3> xdd = j * qdd + s.jdot_qdot.head<3>();
  const Vec<double, 3> lhs =
      z.inertia * (r.acceleration - xdd) + z.damping * (r.velocity - xd) + z.stiffness * (r.position - x);
  const Vec<double, 3> predicted_miss = z.inertia * (j * s.inertia_inverse * j.transpose()) * f_c;
  CHECK_TRUE(max_abs_diff(lhs - f_c, predicted_miss) < 1e-7 * predicted_miss.norm());
  CHECK_TRUE(predicted_miss.norm() > 0.1 * f_c.norm());
}

// Hybrid (43)-(46) on a plane with normal n through the tool point: the
// controller against Theorem 1 with A = [n^T J; T^T J] (constraint and the
// in-plane rows, T an orthonormal basis of the plane), b = [-n^T J-dot q-dot;
// T^T (x** - J-dot q-dot)], F = -(C + G + J_phi^T F_d), u1 = C + G + J_phi^T F_d
// (44); then the arm held by the constraint (KKT solve of M q-ddot = u - C - G
// - A_phi^T lambda, A_phi q-ddot = b_phi): lambda = F_d, in-plane x-ddot = x**.
TEST(ContactControllers, GaussHybridIsTheorem1AndExertsTheDesiredForceOnTheConstrainedModel) {
  std::mt19937 rng(1403);
  for (GaussMetric metric : kMetrics) {
    for (int trial = 0; trial < 3; ++trial) {
      PandaState s(rng);
      PandaGauss::Config c = gauss_config(metric);
      auto& ia = std::get<0>(c.interaction);
      ia.mode = TaskMode::hybrid;
      const Vec<double, 3> n = unit(random_vec<3>(rng, -1.0, 1.0));
      ia.constraint_normal = n;
      ia.normal_force = 12.5;  // F_d = 12.5 n on the environment
      PandaGauss ctrl(c);
      const TaskReference<double, 3> r = some_tool_reference(rng, s);
      const auto out = ctrl.step(measurement_of(s), std::make_tuple(r));  // reads no wrench
      CHECK(out.status == StepStatus::ok);

      const Mat<double, 3, 7> j = s.jacobian.topRows<3>();
      const Vec<double, 3> jdqd = s.jdot_qdot.head<3>();
      Eigen::JacobiSVD<Dyn> plane(Dyn(n.transpose()), Eigen::ComputeFullV);
      const Dyn t = plane.matrixV().rightCols(2);  // T: orthonormal basis of n's orthogonal complement
      const Vec<double, 3> e = r.position - s.kin.tool_position, ed = r.velocity - j * s.qd;
      const Vec<double, 3> x_star = r.acceleration + 20.0 * ed + 100.0 * e;  // (21)
      Dyn a(3, 7);
      DynVec b(3);
      a.row(0) = n.transpose() * j;  // A_phi = J_phi (43)
      b(0) = -n.dot(jdqd);           // b_phi = -J-dot_phi q-dot
      a.bottomRows(2) = t.transpose() * j;
      b.tail(2) = t.transpose() * (x_star - jdqd);
      const DynVec contact = a.row(0).transpose() * 12.5;  // J_phi^T F_d
      const DynVec u1 = s.c_plus_g + contact;
      const DynVec u = theorem1(a, b, s.inertia, -u1, metric_s(metric, s.inertia), u1);
      CHECK_TRUE(max_abs_diff(out.torque, u) < 1e-8 * (1.0 + u.cwiseAbs().maxCoeff()));

      // The constrained model.
      Dyn kkt = Dyn::Zero(8, 8);
      kkt.topLeftCorner(7, 7) = s.inertia;
      kkt.topRightCorner(7, 1) = a.row(0).transpose();
      kkt.bottomLeftCorner(1, 7) = a.row(0);
      DynVec rhs(8);
      rhs.head(7) = out.torque - s.c_plus_g;
      rhs(7) = b(0);
      const DynVec sol = kkt.fullPivLu().solve(rhs);
      const double lambda = sol(7);  // the force along n the tool exerts on the plane
      DOUBLES_EQUAL(12.5, lambda, 1e-7);
      const Vec<double, 3> xdd = j * sol.head(7) + jdqd;
      CHECK_TRUE(max_abs_diff(Dyn(t.transpose() * xdd), Dyn(t.transpose() * x_star)) < 1e-7);
      DOUBLES_EQUAL(0.0, n.dot(xdd), 1e-9);  // A_phi q-ddot = b_phi
    }
  }
}

// The paper's printed (46) (hybrid_control_law): on the constrained model it
// exerts no force, for every metric.
TEST(ContactControllers, PaperHybridLawExertsNoForce) {
  std::mt19937 rng(1404);
  for (GaussMetric metric : kMetrics) {
    PandaState s(rng);
    const Vec<double, 3> n = unit(random_vec<3>(rng, -1.0, 1.0));
    const Mat<double, 1, 7> a_phi = n.transpose() * s.jacobian.topRows<3>();
    const Vec<double, 1> b_phi(-n.dot(s.jdot_qdot.head<3>()));
    const Mat<double, 7, 7> sm = metric_s(metric, s.inertia);
    Vec<double, 7> u;
    hybrid_control_law<double, 7, 1>(s.inertia_inverse, sm, a_phi, b_phi, Vec<double, 1>(12.5), s.c_plus_g, u);
    Dyn kkt = Dyn::Zero(8, 8);
    kkt.topLeftCorner(7, 7) = s.inertia;
    kkt.topRightCorner(7, 1) = a_phi.transpose();
    kkt.bottomLeftCorner(1, 7) = a_phi;
    DynVec rhs(8);
    rhs.head(7) = u - s.c_plus_g;
    rhs(7) = b_phi(0);
    DOUBLES_EQUAL(0.0, kkt.fullPivLu().solve(rhs)(7), 1e-8);
  }
}

namespace {
// One step of OSFTDE with the exact time-delay estimate on the nominal model
// A_bar q-ddot + H = Gamma: a first step at (q, 0) under a constant H that
// holds a known contact force (the robot feels -F_e: H = h + J^T F_e), the
// plant's response over L, a second step at (q, L q-ddot) (q unchanged: the
// O(L^2) drift is left out), and the achieved x-ddot under the second torque.
struct OsftdeOneStep {
  Vec<double, 3> xdd, x, xd, f_e;
  Vec<double, 3> jdot_qdot;  // J-dot q-dot at the second sample, which the delayed estimate sees as 0 (q held)
  TaskReference<double, 3> r;
  TargetImpedance<double, 3> z;
};

OsftdeOneStep osftde_one_step(TaskMode mode, bool sensed, const Vec<double, 3>& desired_force,
                              const Vec<double, 3>& normal = Vec<double, 3>::Zero()) {
  std::mt19937 rng(1405);
  PandaState s(rng);
  OsftdeOneStep res;
  res.z = some_impedance(rng);
  res.r = some_tool_reference(rng, s);
  const double period = 1e-3;
  PandaOsftde::Config c;
  c.kinematics = s.model;
  c.nominal_inertia_inverse = s.inertia_inverse;  // A_bar = A(q): the nominal model is the plant
  c.period = period;
  std::get<0>(c.gains) = position_gains();
  c.torque_limit.setConstant(1e6);
  auto& ia = std::get<0>(c.interaction);
  ia.mode = mode;
  ia.impedance = res.z;
  ia.desired_force = desired_force;
  ia.sensed = sensed;
  ia.constraint_normal = normal;
  PandaOsftde ctrl(c);

  WrenchMeasurement<double> w;
  w.force = Vec<double, 3>(4.0, -6.0, -15.0);  // in the tool frame
  w.valid = true;
  res.f_e = s.kin.tool_rotation * w.force;
  const Mat<double, 3, 7> j = s.jacobian.topRows<3>();
  const Vec<double, 7> h = s.c_plus_g + j.transpose() * res.f_e;  // constant H with the contact

  JointMeasurement<double, 7> m0;
  m0.q = s.q;
  const auto out0 = ctrl.step(m0, std::make_tuple(res.r), StepInterval<double, 7>{}, w);
  const Vec<double, 7> qdd0 = s.inertia_inverse * (out0.torque - h);
  JointMeasurement<double, 7> m1 = m0;
  m1.qd = period * qdd0;
  const auto out1 = ctrl.step(m1, std::make_tuple(res.r), StepInterval<double, 7>{1, out0.torque}, w);
  CHECK(out1.status == StepStatus::ok);
  const Vec<double, 7> qdd1 = s.inertia_inverse * (out1.torque - h);
  SpatialKinematics<double, 7> k;
  forward_kinematics(s.model, m1.q, k);
  res.x = k.tool_position;
  res.xd = j * m1.qd;
  res.jdot_qdot = tool_jdot_qdot(s.model, k, m1.qd).head<3>();
  res.xdd = j * qdd1 + res.jdot_qdot;
  return res;
}
}  // namespace

// (19): Lambda_id (x-ddot_id - x-ddot) + B_id (x-dot_id - x-dot) + K_id (x_id - x) = F_e,
// up to the one term the one-step setup hides from the estimate: with q held
// over L its delayed J-dot q-dot is 0, so x-ddot = x** + J-dot q-dot and the
// left side is F_e - Lambda_id J-dot q-dot (here |Lambda J-dot q-dot| ~ 1e-4 N of 17 N).
TEST(ContactControllers, OsftdeImpedanceAchievesEq19WithTheExactEstimate) {
  const OsftdeOneStep o = osftde_one_step(TaskMode::impedance, true, Vec<double, 3>::Zero());
  const Vec<double, 3> lhs = o.z.inertia * (o.r.acceleration - o.xdd) + o.z.damping * (o.r.velocity - o.xd) +
                             o.z.stiffness * (o.r.position - o.x);
  CHECK_TRUE(max_abs_diff(Vec<double, 3>(lhs + o.z.inertia * o.jdot_qdot), o.f_e) < 1e-9 * o.f_e.norm());
  CHECK_TRUE(max_abs_diff(lhs, o.f_e) < 1e-4 * o.f_e.norm());
}

// Unsensed (F_ei = 0): the estimate rejects the contact force, the loop is
// the position law (21) with K_v = Lambda^-1 B, K_p = Lambda^-1 K (22).
TEST(ContactControllers, OsftdeImpedanceWithoutTheSensorRejectsTheContactForce) {
  const OsftdeOneStep o = osftde_one_step(TaskMode::impedance, false, Vec<double, 3>::Zero());
  const Vec<double, 3> lhs = o.z.inertia * (o.r.acceleration - o.xdd) + o.z.damping * (o.r.velocity - o.xd) +
                             o.z.stiffness * (o.r.position - o.x);
  CHECK_TRUE((Vec<double, 3>(lhs + o.z.inertia * o.jdot_qdot).norm() < 1e-9 * o.f_e.norm()));
}

// (24)-(25): Lambda_id (x-ddot_id - x-ddot) + B_id (x-dot_id - x-dot) = F_e - F_eid.
TEST(ContactControllers, OsftdeImplicitForceAchievesEq24WithTheExactEstimate) {
  const Vec<double, 3> f_d(0.0, 0.0, -10.0);
  const OsftdeOneStep o = osftde_one_step(TaskMode::implicit_force, true, f_d);
  const Vec<double, 3> lhs = o.z.inertia * (o.r.acceleration - o.xdd) + o.z.damping * (o.r.velocity - o.xd);
  CHECK_TRUE(max_abs_diff(Vec<double, 3>(lhs + o.z.inertia * o.jdot_qdot), Vec<double, 3>(o.f_e - f_d)) <
             1e-9 * o.f_e.norm());
}

// (24) along the normal n of a constraint, (20) across it: the achieved
// acceleration is n n^T x**_(24) + (I - n n^T) x**_(20), both laws written out
// here from the paper's equations (plus the J-dot q-dot the one-step setup
// hides from the estimate, as above).
TEST(ContactControllers, OsftdeImplicitForceAlongANormalKeepsTheImpedanceAcrossIt) {
  const Vec<double, 3> f_d(0.0, 0.0, -10.0);
  const Vec<double, 3> n = Vec<double, 3>(0.2, -0.1, 1.0).normalized();
  const OsftdeOneStep o = osftde_one_step(TaskMode::implicit_force, true, f_d, n);
  const Vec<double, 3> ed = o.r.velocity - o.xd;
  const Vec<double, 3> x24 = o.r.acceleration + o.z.inertia.inverse() * (o.z.damping * ed + f_d - o.f_e);
  const Vec<double, 3> x20 =
      o.r.acceleration + o.z.inertia.inverse() * (o.z.damping * ed + o.z.stiffness * (o.r.position - o.x) - o.f_e);
  const Vec<double, 3> expected = n * n.dot(x24) + (x20 - n * n.dot(x20));
  const Vec<double, 3> achieved = o.xdd - o.jdot_qdot;
  CHECK_TRUE(max_abs_diff(achieved, expected) < 1e-9 * (1.0 + expected.norm()));
  // The two laws differ along n and across it: the check can tell them apart.
  CHECK_TRUE(std::abs(n.dot(x24 - x20)) > 1e-3);
  CHECK_TRUE((x24 - x20 - n * n.dot(x24 - x20)).norm() > 1e-3);
}

// set_interaction between steps: the step then equals a controller built with
// those settings; settings a task cannot take latch fault_invalid_model.
TEST(ContactControllers, SetInteractionBetweenStepsActsAsTheConstructorsSettings) {
  std::mt19937 rng(1408);
  PandaState s(rng);
  const auto refs = std::make_tuple(some_tool_reference(rng, s));
  const WrenchMeasurement<double> w = some_wrench(rng);
  PandaGauss::Config c = gauss_config(GaussMetric::inverse_inertia);
  PandaGauss switched(c);
  CHECK(switched.step(measurement_of(s), refs, w).status == StepStatus::ok);
  auto& ia = std::get<0>(c.interaction);
  ia.mode = TaskMode::hybrid;
  ia.constraint_normal = Vec<double, 3>::UnitZ();
  ia.normal_force = -10.0;
  switched.set_interaction(c.interaction);
  PandaGauss built(c);
  const auto a = switched.step(measurement_of(s), refs, w);
  const auto b = built.step(measurement_of(s), refs, w);
  CHECK(a.status == StepStatus::ok);
  CHECK_TRUE(max_abs_diff(a.torque, b.torque) == 0.0);

  PandaOsftde::Config oc;
  oc.kinematics = s.model;
  oc.nominal_inertia_inverse = s.inertia_inverse;
  oc.torque_limit.setConstant(kTorqueLimit);
  std::get<0>(oc.gains) = position_gains();
  PandaOsftde osftde(oc);
  CHECK(osftde.step(measurement_of(s), refs, StepInterval<double, 7>{}, w).status == StepStatus::ok);
  osftde.set_interaction(c.interaction);  // hybrid is not an OSFTDE mode
  const auto refused = osftde.step(measurement_of(s), refs, StepInterval<double, 7>{}, w);
  CHECK(refused.status == StepStatus::fault_invalid_model);
  CHECK_TRUE(refused.torque.isZero(0.0));
}

// The wrench referred from a sensor mounted off the tool point: the force is
// rotated, and the step equals the one with the wrench given in the tool frame.
TEST(ContactControllers, SensorMountRotatesTheForceIntoTheToolFrame) {
  std::mt19937 rng(1406);
  PandaState s(rng);
  PandaGauss::Config c = gauss_config(GaussMetric::inverse_inertia);
  auto& ia = std::get<0>(c.interaction);
  ia.mode = TaskMode::impedance;
  ia.impedance = some_impedance(rng);
  PandaGauss tool_frame(c);
  c.sensor.rotation = Eigen::AngleAxisd(0.7, unit(Vec<double, 3>(1, 2, 3))).toRotationMatrix();
  c.sensor.translation = Vec<double, 3>(0.0, 0.0, -0.03);
  PandaGauss mounted(c);
  const auto refs = std::make_tuple(some_tool_reference(rng, s));
  WrenchMeasurement<double> w = some_wrench(rng);
  const auto a = tool_frame.step(measurement_of(s), refs, w);
  w.force = c.sensor.rotation.transpose() * w.force;  // the same force, in the sensor's frame
  const auto b = mounted.step(measurement_of(s), refs, w);
  CHECK_TRUE(max_abs_diff(a.torque, b.torque) < 1e-9 * (1.0 + a.torque.cwiseAbs().maxCoeff()));
}

// A task that reads the wrench and gets none, an invalid or a NaN one: a
// latched fault_invalid_measurement with zero torque; position mode needs none.
TEST(ContactControllers, InvalidOrNonFiniteWrenchLatchesAFaultWithZeroTorque) {
  std::mt19937 rng(1407);
  PandaState s(rng);
  const auto refs = std::make_tuple(some_tool_reference(rng, s));
  PandaGauss::Config c = gauss_config(GaussMetric::inverse_inertia);
  PandaGauss position(c);
  CHECK(position.step(measurement_of(s), refs).status == StepStatus::ok);  // no wrench needed

  std::get<0>(c.interaction).mode = TaskMode::impedance;
  WrenchMeasurement<double> bad[3];
  bad[0].valid = false;                                // no reading this cycle
  bad[1] = some_wrench(rng);
  bad[1].force(2) = std::nan("");                      // NaN force
  bad[2] = some_wrench(rng);
  bad[2].moment(0) = INFINITY;                         // inf moment
  for (const auto& w : bad) {
    PandaGauss g(c);
    const auto out = g.step(measurement_of(s), refs, w);
    CHECK(out.status == StepStatus::fault_invalid_measurement);
    CHECK_TRUE(out.torque.isZero(0.0));
    const auto again = g.step(measurement_of(s), refs, some_wrench(rng));  // latched until reset()
    CHECK(again.status == StepStatus::fault_invalid_measurement);
    g.reset();
    CHECK(g.step(measurement_of(s), refs, some_wrench(rng)).status == StepStatus::ok);
  }
  PandaGauss g(c);
  CHECK(g.step(measurement_of(s), refs).status == StepStatus::fault_invalid_measurement);  // step without a wrench

  PandaOsftde::Config oc;
  oc.kinematics = s.model;
  oc.nominal_inertia_inverse = s.inertia_inverse;
  oc.torque_limit.setConstant(kTorqueLimit);
  std::get<0>(oc.gains) = position_gains();
  std::get<0>(oc.interaction).mode = TaskMode::implicit_force;
  PandaOsftde o(oc);
  const auto oo = o.step(measurement_of(s), refs, StepInterval<double, 7>{}, bad[1]);
  CHECK(oo.status == StepStatus::fault_invalid_measurement);
  CHECK_TRUE(oo.torque.isZero(0.0));
  std::get<0>(oc.interaction).sensed = false;  // no sensor: nothing to read
  PandaOsftde unsensed(oc);
  CHECK(unsensed.step(measurement_of(s), refs, StepInterval<double, 7>{}, bad[0]).status == StepStatus::ok);
}

// Settings a task cannot take: a non-SPD Lambda_id, a NaN stiffness, a
// hybrid normal that is not unit, hybrid in OSFTDE: fault_invalid_model.
TEST(ContactControllers, SettingsATaskCannotTakeLatchFaultInvalidModel) {
  std::mt19937 rng(1408);
  PandaState s(rng);
  const auto refs = std::make_tuple(some_tool_reference(rng, s));
  const WrenchMeasurement<double> w = some_wrench(rng);
  PandaGauss::Config c = gauss_config(GaussMetric::inverse_inertia);
  auto& ia = std::get<0>(c.interaction);
  ia.mode = TaskMode::impedance;
  ia.impedance.inertia = -Mat<double, 3, 3>::Identity();
  CHECK(PandaGauss(c).step(measurement_of(s), refs, w).status == StepStatus::fault_invalid_model);
  ia.impedance.inertia.setIdentity();
  ia.impedance.stiffness(1, 1) = std::nan("");
  CHECK(PandaGauss(c).step(measurement_of(s), refs, w).status == StepStatus::fault_invalid_model);
  ia.impedance.stiffness.setZero();
  ia.mode = TaskMode::hybrid;
  ia.constraint_normal = Vec<double, 3>(0, 0, 2);
  CHECK(PandaGauss(c).step(measurement_of(s), refs, w).status == StepStatus::fault_invalid_model);
  ia.constraint_normal = Vec<double, 3>(0, 0, -1);
  CHECK(PandaGauss(c).step(measurement_of(s), refs, w).status == StepStatus::ok);

  PandaOsftde::Config oc;
  oc.kinematics = s.model;
  oc.nominal_inertia_inverse = s.inertia_inverse;
  oc.torque_limit.setConstant(kTorqueLimit);
  std::get<0>(oc.interaction) = ia;  // hybrid: not an OSFTDE mode
  const auto out = PandaOsftde(oc).step(measurement_of(s), refs, StepInterval<double, 7>{}, w);
  CHECK(out.status == StepStatus::fault_invalid_model);
  CHECK_TRUE(out.torque.isZero(0.0));
  ia.mode = TaskMode::implicit_force;  // its normal: zero or unit
  ia.constraint_normal = Vec<double, 3>(0, 0, 2);
  std::get<0>(oc.interaction) = ia;
  CHECK(PandaOsftde(oc).step(measurement_of(s), refs, StepInterval<double, 7>{}, w).status ==
        StepStatus::fault_invalid_model);
  ia.constraint_normal = Vec<double, 3>(0, 0, 1);
  std::get<0>(oc.interaction) = ia;
  CHECK(PandaOsftde(oc).step(measurement_of(s), refs, StepInterval<double, 7>{}, w).status == StepStatus::ok);
}

// A hybrid force beyond the torque limit is clamped (the existing guard).
TEST(ContactControllers, HybridForceBeyondTheTorqueLimitIsClamped) {
  std::mt19937 rng(1409);
  PandaState s(rng);
  PandaGauss::Config c = gauss_config(GaussMetric::inverse_inertia);
  c.torque_limit = test::kPandaTorqueLimit;
  auto& ia = std::get<0>(c.interaction);
  ia.mode = TaskMode::hybrid;
  ia.constraint_normal = Vec<double, 3>(0, 0, -1);
  ia.normal_force = 1e4;
  const auto out = PandaGauss(c).step(measurement_of(s), std::make_tuple(some_tool_reference(rng, s)));
  CHECK(out.status == StepStatus::torque_saturated);
  CHECK_TRUE(((out.torque.cwiseAbs() - test::kPandaTorqueLimit).array() <= 0.0).all());
}

namespace {
// The paper's 2-DOF arm (0.5 m, 1 kg rods) with the pairs of (21), l = 0.04 m.
Overactuated::Config overactuated_config() {
  Overactuated::Config c;
  c.model = uniform_rod_chain<double, 2>(0.5, 1.0);
  const double l = 0.04;
  c.actuation << -l, l, 0, 0, 0, 0, -l, l;  // (21)
  c.gains.kp.setConstant(100.0);
  c.gains.kv.setConstant(20.0);
  c.actuator_limit.setConstant(1e6);
  return c;
}
}  // namespace

// D u = M b + C + G, and u is the weighted pseudo-inverse
// u1 + W^-1 D^T (D W^-1 D^T)^-1 (tau - D u1), N = W = diag(w); with W = I,
// u1 = 0 the paper's (23)-(24), D^+ (M b + C + G) (D^+ by SVD here).
TEST(ContactControllers, OveractuatedLawMeetsTheInverseDynamicsTorqueAtLeastMetric) {
  std::mt19937 rng(1410);
  for (int trial = 0; trial < 6; ++trial) {
    Overactuated::Config c = overactuated_config();
    const bool paper = trial == 0;
    if (!paper) {
      c.metric = random_vec<4>(rng, 0.2, 5.0);
      c.pretension = random_vec<4>(rng, 0.0, 100.0);
    }
    Overactuated ctrl(c);
    JointMeasurement<double, 2> m;
    m.q = random_vec<2>(rng, -1.5, 1.5);
    m.qd = random_vec<2>(rng, -1.0, 1.0);
    TaskReference<double, 2> r;
    r.position = m.q + random_vec<2>(rng, -0.1, 0.1);
    r.velocity = random_vec<2>(rng, -0.5, 0.5);
    r.acceleration = random_vec<2>(rng, -2.0, 2.0);
    const auto out = ctrl.step(m, r);
    CHECK(out.status == StepStatus::ok);

    PlanarKinematics<double, 2> k;
    forward_kinematics(c.model, m.q, k);
    const Mat<double, 2, 2> inertia = mass_matrix(c.model, k);
    const Vec<double, 2> b =
        r.acceleration + c.gains.kv.cwiseProduct(r.velocity - m.qd) + c.gains.kp.cwiseProduct(r.position - m.q);  // (15)
    const Vec<double, 2> tau = inertia * b + nonlinear_effects(c.model, k, m.qd);  // (18)
    const Dyn d = c.actuation;
    CHECK_TRUE(max_abs_diff(Vec<double, 2>(c.actuation * out.torque), tau) < 1e-9 * (1.0 + tau.norm()));
    const Dyn w_inv = Dyn(c.metric.cwiseInverse().asDiagonal());
    const DynVec closed = c.pretension + w_inv * d.transpose() * (d * w_inv * d.transpose()).inverse() *
                                             (tau - c.actuation * c.pretension);
    CHECK_TRUE(max_abs_diff(out.torque, closed) < 1e-9 * (1.0 + closed.cwiseAbs().maxCoeff()));
    if (paper) {
      Eigen::JacobiSVD<Dyn> svd(d, Eigen::ComputeFullU | Eigen::ComputeFullV);
      const DynVec d_pinv_tau = svd.solve(DynVec(tau));  // D^+ tau (23)-(24)
      CHECK_TRUE(max_abs_diff(out.torque, d_pinv_tau) < 1e-9 * (1.0 + d_pinv_tau.cwiseAbs().maxCoeff()));
      CHECK_TRUE((out.torque.array() < 0.0).any());  // a pair pushes: the paper's u is not a muscle's
    }
    // Least metric: any other solution u + z, D z = 0, costs more.
    Eigen::JacobiSVD<Dyn> svd(d, Eigen::ComputeFullV);
    const Dyn null_space = svd.matrixV().rightCols(2);
    const auto cost = [&](const DynVec& u) {
      return (u - c.pretension).dot(c.metric.asDiagonal() * (u - c.pretension));
    };
    for (int z = 0; z < 4; ++z) {
      const DynVec other = out.torque + null_space * random_vec<2>(rng, -5.0, 5.0);
      CHECK_TRUE(cost(other) >= cost(out.torque) - 1e-9);
    }
  }
}

TEST(ContactControllers, OveractuatedFaultsOnNonFiniteInputAndClampsToTheActuatorLimit) {
  Overactuated::Config c = overactuated_config();
  Overactuated ctrl(c);
  JointMeasurement<double, 2> m;
  TaskReference<double, 2> r;
  m.q(1) = std::nan("");
  const auto out = ctrl.step(m, r);
  CHECK(out.status == StepStatus::fault_invalid_measurement);
  CHECK_TRUE(out.torque.isZero(0.0));
  m.q(1) = 0.0;
  CHECK(ctrl.step(m, r).status == StepStatus::fault_invalid_measurement);  // latched
  ctrl.reset();
  r.velocity(0) = INFINITY;
  CHECK(ctrl.step(m, r).status == StepStatus::fault_invalid_reference);
  ctrl.reset();
  r.velocity(0) = 0.0;
  r.position(0) = 1.0;
  c.actuator_limit.setConstant(50.0);
  Overactuated limited(c);
  const auto clamped = limited.step(m, r);
  CHECK(clamped.status == StepStatus::torque_saturated);
  CHECK_TRUE((clamped.torque.cwiseAbs().array() <= 50.0).all());
  c.metric(2) = 0.0;  // not a metric
  CHECK(Overactuated(c).step(m, r).status == StepStatus::fault_invalid_model);
}

// The limits are required (controller_common.hpp): a Gauss controller or an
// overactuated one whose Config leaves them at the default states none and
// commands nothing (fault_invalid_model, zero torque); stated, it runs.
TEST(ContactControllers, GaussAndOveractuatedWithoutStatedLimitsRefuseToRun) {
  std::mt19937 rng(1410);
  PandaState s(rng);
  const auto refs = std::make_tuple(some_tool_reference(rng, s));
  PandaGauss::Config c = gauss_config(GaussMetric::inverse_inertia);
  CHECK(PandaGauss(c).step(measurement_of(s), refs).status == StepStatus::ok);
  c.torque_limit = PandaGauss::Config{}.torque_limit;
  const auto g = PandaGauss(c).step(measurement_of(s), refs);
  CHECK(g.status == StepStatus::fault_invalid_model);
  CHECK_TRUE(g.torque.isZero(0.0));

  Overactuated::Config oc = overactuated_config();
  JointMeasurement<double, 2> m;
  TaskReference<double, 2> r;
  CHECK(Overactuated(oc).step(m, r).status == StepStatus::ok);
  oc.actuator_limit = Overactuated::Config{}.actuator_limit;
  const auto o = Overactuated(oc).step(m, r);
  CHECK(o.status == StepStatus::fault_invalid_model);
  CHECK_TRUE(o.torque.isZero(0.0));
}
