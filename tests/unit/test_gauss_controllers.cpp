// The Gauss-principle controllers (Peters et al. 2005, Sec. IV): the closed
// form against the prioritised OSF with a null-space posture, and the
// controllers' reactions (the laws themselves: test_gauss.cpp).
#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "alloc_counter.hpp"
#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/gauss.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/planar_chain.hpp"
#include "gauss_test_state.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_vec;
using osftde::test::PandaState;
using osftde::test::kMetrics;
using osftde::test::measurement_of;
using osftde::test::position_gains;
using osftde::test::some_tool_reference;

TEST_GROUP(GaussController){};

namespace {
using PandaGauss = GaussController<SpatialChain<double, 7>, ToolPositionTask>;
using PandaOsf = OsfController<SpatialChain<double, 7>, ToolPositionTask>;
using PandaOsftde = OsftdeController<SpatialChain<double, 7>, ToolPositionTask>;

NullSpacePosture<double, 7> panda_posture() {
  NullSpacePosture<double, 7> p;
  p.enabled = true;
  p.rest << 0, -0.3, 0, -2.0, 0, 1.8, 0.8;
  p.kp.setConstant(25.0);
  p.kv.setConstant(10.0);
  return p;
}

// The Panda's tool-position Gauss controller with the tests' gains and posture.
PandaGauss::Config panda_gauss_config(const SpatialChain<double, 7>& model, GaussMetric metric,
                                      const Vec<double, 7>& torque_limit) {
  PandaGauss::Config c;
  c.model = model;
  c.metric = metric;
  std::get<0>(c.gains) = position_gains();
  c.posture = panda_posture();
  c.torque_limit = torque_limit;
  return c;
}

std::tuple<TaskReference<double, 3>> some_reference(std::mt19937& rng, const PandaState& s) {
  return {some_tool_reference(rng, s)};
}
}  // namespace

// Two different algorithms for the same law: the prioritised OSF (one level,
// null-space posture N^T (A u0acc + b + g)) and the closed form (32).
TEST(GaussController, MetricInverseInertiaEqualsOsfWithNullSpacePosture) {
  std::mt19937 rng(31);
  const PandaGauss::Config gc = panda_gauss_config(models::panda<double>(), GaussMetric::inverse_inertia,
                                                   Vec<double, 7>::Constant(1e3));  // the laws unclamped
  PandaOsf::Config oc;
  oc.inertia_model = oc.nonlinear_model = gc.model;
  std::get<0>(oc.gains) = position_gains();
  oc.posture = panda_posture();
  oc.torque_limit = gc.torque_limit;
  PandaGauss gauss(gc);
  PandaOsf osf(oc);
  for (int trial = 0; trial < 5; ++trial) {
    PandaState s(rng);
    const JointMeasurement<double, 7> m = measurement_of(s);
    const auto refs = some_reference(rng, s);
    const auto a = gauss.step(m, refs);
    const auto b = osf.step(m, refs);
    CHECK_TRUE(a.status == StepStatus::ok);
    CHECK_TRUE(max_abs_diff(a.torque, b.torque) < 1e-8 * (1.0 + a.torque.norm()));
  }
}

// The realised tool acceleration is x** - ... i.e. x-ddot = x** for every
// metric (exact model), while the joint motion differs between metrics.
TEST(GaussController, EveryMetricRealisesTheTaskAcceleration) {
  std::mt19937 rng(32);
  PandaState s(rng);
  const JointMeasurement<double, 7> m = measurement_of(s);
  const auto refs = some_reference(rng, s);
  const TaskReference<double, 3>& r = std::get<0>(refs);
  const Vec<double, 3> x_star = r.acceleration + 20.0 * (r.velocity - s.jacobian.topRows<3>() * s.qd) +
                                100.0 * (r.position - s.kin.tool_position);
  Vec<double, 7> first_qdd = Vec<double, 7>::Zero();
  for (GaussMetric metric : kMetrics) {
    PandaGauss g(panda_gauss_config(s.model, metric, Vec<double, 7>::Constant(1e4)));
    const auto out = g.step(m, refs);
    CHECK_TRUE(out.status == StepStatus::ok);
    const Vec<double, 7> qdd = s.inertia.llt().solve(out.torque - s.c_plus_g);
    const Vec<double, 3> x_ddot = s.jacobian.topRows<3>() * qdd + s.jdot_qdot.head<3>();
    CHECK_TRUE(max_abs_diff(x_ddot, x_star) < 1e-8 * (1.0 + x_star.norm()));
    if (metric == kMetrics[0]) {
      first_qdd = qdd;
    } else {
      CHECK_TRUE((qdd - first_qdd).norm() > 1e-4);
    }
  }
}

// The paper's arm stretched out (q2 = q3 = 0) is a singular posture of the
// end-effector position task. On both sides of it and at it, every metric
// gives a finite torque within the limit, reports the singular task when it
// damps, and the torque is continuous through the singularity.
TEST(GaussController, SingularPostureGivesBoundedContinuousTorqueOnBothSides) {
  using PlanarGauss = GaussController<PlanarChain<double, 3>, EndEffectorPositionTask>;
  for (GaussMetric metric : kMetrics) {
    PlanarGauss::Config c;
    c.model = paper_3dof_arm<double>();
    c.metric = metric;
    std::get<0>(c.gains).kp.setConstant(100.0);
    std::get<0>(c.gains).kv.setConstant(20.0);
    c.posture.enabled = true;
    c.posture.rest = Vec<double, 3>(0.5, 0.5, 0.5);
    c.posture.kp.setConstant(25);
    c.posture.kv.setConstant(10);
    c.torque_limit = Vec<double, 3>::Constant(200.0);
    auto torque_at = [&](double delta, StepStatus* status) {
      PlanarGauss g(c);
      JointMeasurement<double, 3> m;
      m.q = Vec<double, 3>(0.3, delta, -delta);
      std::tuple<TaskReference<double, 2>> refs;
      std::get<0>(refs).position = Vec<double, 2>(0.3, 1.2);  // pulls the tool inward, along the lost direction
      const auto out = g.step(m, refs);
      if (status) *status = out.status;
      CHECK_TRUE(out.torque.allFinite());
      CHECK_TRUE((out.torque.cwiseAbs().array() <= 200.0).all());
      return out.torque;
    };
    StepStatus st = StepStatus::ok;
    const Vec<double, 3> at = torque_at(0.0, &st);
    CHECK_TRUE(st == StepStatus::singular_task || st == StepStatus::torque_saturated);
    // Below the cut-off the damped gain is linear in the distance to the
    // singularity: the torque converges to its value at the singularity, from
    // either side, a hundredfold closer for a hundredfold smaller distance.
    for (double side : {-1.0, 1.0}) {
      const double far = max_abs_diff(torque_at(side * 1e-7, nullptr), at);
      const double near = max_abs_diff(torque_at(side * 1e-9, nullptr), at);
      CHECK_TRUE(near <= 0.02 * far + 1e-9);
      CHECK_TRUE(near < 1e-2 * (1.0 + at.norm()));
    }
    torque_at(0.6, &st);  // well away: the exact law
    CHECK_TRUE(st == StepStatus::ok || st == StepStatus::torque_saturated);
  }
}

// The conditioning each metric reports against the singular values of the
// matrix its law pseudo-inverts, by an SVD: X = J (31), J M^-1/2 (32, the
// Gram matrix J M^-1 J^T), J M^-1 (33), J M^-1 S (torque limits). Away from
// singular postures the Cholesky path's bound 1 / (sum sigma^-2 sum sigma^2);
// at the stretched 3-DOF arm below the damping threshold, 1e-6.
TEST(GaussController, ConditioningIsThatOfTheMatrixTheMetricInverts) {
  std::mt19937 rng(35);
  for (int trial = 0; trial < 3; ++trial) {
    PandaState s(rng);
    const JointMeasurement<double, 7> m = measurement_of(s);
    const auto refs = some_reference(rng, s);
    const Mat<double, 3, 7> j = s.jacobian.topRows<3>();
    const Eigen::LLT<Mat<double, 7, 7>> minv_llt(s.inertia_inverse);
    for (GaussMetric metric : kMetrics) {
      Mat<double, 3, 7> x;
      switch (metric) {
        case GaussMetric::inverse_inertia_squared: x = j; break;
        case GaussMetric::inverse_inertia: x = j * Mat<double, 7, 7>(minv_llt.matrixL()); break;  // X X^T = J M^-1 J^T
        case GaussMetric::identity: x = j * s.inertia_inverse; break;
        case GaussMetric::inverse_torque_limit:
          x = j * s.inertia_inverse * test::kPandaTorqueLimit.cwiseSqrt().asDiagonal();
          break;
      }
      const Vec<double, 3> sigma = Eigen::JacobiSVD<Mat<double, 3, 7>>(x).singularValues();
      const double expected = 1.0 / (sigma.cwiseAbs2().cwiseInverse().sum() * sigma.squaredNorm());
      PandaGauss g(panda_gauss_config(s.model, metric, test::kPandaTorqueLimit));
      const auto out = g.step(m, refs);
      CHECK_TRUE(expected > 1e-6 && expected <= 1.0 / 3.0);
      CHECK_TRUE(std::abs(out.conditioning - expected) < 1e-9 * expected);
    }
  }
  using PlanarGauss = GaussController<PlanarChain<double, 3>, EndEffectorPositionTask>;
  for (GaussMetric metric : kMetrics) {
    PlanarGauss::Config c;
    c.model = paper_3dof_arm<double>();
    c.metric = metric;
    c.torque_limit = Vec<double, 3>::Constant(200.0);
    PlanarGauss g(c);
    JointMeasurement<double, 3> m;
    std::tuple<TaskReference<double, 2>> refs;
    std::get<0>(refs).position = Vec<double, 2>(0.3, 1.2);
    m.q = Vec<double, 3>(0.3, 1e-5, -1e-5);  // next to the stretched arm
    const auto near = g.step(m, refs);
    CHECK_TRUE(near.conditioning >= 0.0 && near.conditioning < 1e-6);
    CHECK_TRUE(near.status == StepStatus::singular_task || near.status == StepStatus::torque_saturated);
    m.q = Vec<double, 3>(0.3, 0.6, -0.6);  // bent: the exact law
    CHECK_TRUE(g.step(m, refs).conditioning > 1e-4);
  }
}

TEST(GaussController, NonFiniteMeasurementLatchesZeroTorque) {
  PandaGauss::Config c;
  c.model = models::panda<double>();
  c.torque_limit = test::kPandaTorqueLimit;
  PandaGauss g(c);
  JointMeasurement<double, 7> m;
  m.q << 0, -0.3, 0, -2.0, 0, 1.8, 0.8;
  m.qd(2) = std::nan("");
  const auto out = g.step(m, {});
  CHECK_TRUE(out.status == StepStatus::fault_invalid_measurement);
  CHECK_TRUE(out.torque.isZero(0.0));
  m.qd(2) = 0.0;
  CHECK_TRUE(g.step(m, {}).status == StepStatus::fault_invalid_measurement);  // latched
  g.reset();
  CHECK_FALSE(is_fault(g.step(m, {}).status));
}

// With stated torque limits, so that the fault is the model's (without them
// every step latches fault_invalid_model for the limits alone).
TEST(GaussController, ModelInertiaThatIsNotPositiveDefiniteIsAFault) {
  PandaGauss::Config c;
  c.model = models::panda<double>();
  c.torque_limit = test::kPandaTorqueLimit;
  for (int i = 0; i < 7; ++i) {
    c.model.mass[std::size_t(i)] = -c.model.mass[std::size_t(i)];
    c.model.inertia[std::size_t(i)] = -c.model.inertia[std::size_t(i)];
  }
  PandaGauss g(c);
  JointMeasurement<double, 7> m;
  m.q << 0, -0.3, 0, -2.0, 0, 1.8, 0.8;
  const auto out = g.step(m, {});
  CHECK_TRUE(out.status == StepStatus::fault_invalid_model);
  CHECK_TRUE(out.torque.isZero(0.0));
  CHECK_TRUE(g.faulted());
}

// A metric that is none of the four (a corrupt Config: the enum holds any byte)
// has no law to run: fault_invalid_model, zero torque, latched.
TEST(GaussController, AMetricThatIsNoneOfTheFourIsAFault) {
  PandaGauss::Config c;
  c.model = models::panda<double>();
  c.torque_limit = test::kPandaTorqueLimit;
  c.metric = static_cast<GaussMetric>(4);
  PandaGauss g(c);
  JointMeasurement<double, 7> m;
  m.q << 0, -0.3, 0, -2.0, 0, 1.8, 0.8;
  m.qd.setZero();
  for (int k = 0; k < 2; ++k) {
    const auto out = g.step(m, {});
    CHECK_TRUE(out.status == StepStatus::fault_invalid_model);
    CHECK_TRUE(out.torque.isZero(0.0));
  }
  CHECK_TRUE(g.faulted());
  c.metric = GaussMetric::inverse_inertia;  // the same Config with a metric runs
  PandaGauss h(c);
  CHECK_FALSE(is_fault(h.step(m, {}).status));
}

// OSFTDE's null-space posture acts only in the residual null space of the
// tasks with respect to A_bar: J A_bar^-1 (Gamma_with - Gamma_without) = 0.
TEST(GaussController, OsftdePostureBehaviourStaysInTheTaskNullSpace) {
  std::mt19937 rng(33);
  const SpatialChain<double, 7> model = models::panda<double>();
  PandaOsftde::Config c;
  c.kinematics = model;
  PandaState s0(rng);
  const Mat<double, 7, 7> a_bar = s0.inertia + 0.05 * Mat<double, 7, 7>::Identity();
  c.nominal_inertia_inverse = a_bar.inverse();
  std::get<0>(c.gains) = position_gains();
  c.torque_limit = Vec<double, 7>::Constant(1e6);
  PandaOsftde without(c);
  c.posture = panda_posture();
  PandaOsftde with(c);
  for (int k = 0; k < 3; ++k) {  // the first step has no history; later steps add the joint-space TDE
    PandaState s(rng);
    JointMeasurement<double, 7> m;
    m.q = s.q;
    m.qd = s.qd;
    const auto refs = some_reference(rng, s);
    const Vec<double, 7> d = with.step(m, refs).torque - without.step(m, refs).torque;
    CHECK_TRUE(d.norm() > 1e-2);
    CHECK_TRUE((s.jacobian.topRows<3>() * c.nominal_inertia_inverse * d).norm() < 1e-9 * d.norm());
  }
}

// With stated torque limits: without them every step latches
// fault_invalid_model at its first check, and counting those steps would
// prove nothing. The steps counted here compute the law (not a fault).
TEST(GaussController, StepsAllocateNothing) {
  std::mt19937 rng(34);
  PandaState s(rng);
  const JointMeasurement<double, 7> m = measurement_of(s);
  const auto refs = some_reference(rng, s);
  for (GaussMetric metric : kMetrics) {
    PandaGauss g(panda_gauss_config(s.model, metric, test::kPandaTorqueLimit));
    osftde::test::CountAllocations count;
    bool computed = true;
    for (int i = 0; i < 10; ++i) computed = !is_fault(g.step(m, refs).status) && computed;
    LONGS_EQUAL(0, count.count());
    CHECK_TRUE(computed);
  }
  PandaOsftde::Config oc;
  oc.kinematics = s.model;
  oc.nominal_inertia_inverse = s.inertia_inverse;
  oc.posture = panda_posture();
  oc.torque_limit = test::kPandaTorqueLimit;
  PandaOsftde o(oc);
  osftde::test::CountAllocations count;
  bool computed = true;
  for (int i = 0; i < 10; ++i) computed = !is_fault(o.step(m, refs).status) && computed;
  LONGS_EQUAL(0, count.count());
  CHECK_TRUE(computed);
}
