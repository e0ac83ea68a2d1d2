// Reference accelerations (20)-(25) against the target impedance (19) they
// are derived from.
#include "osftde/reference.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_spd;
using osftde::test::random_vec;

TEST_GROUP(Reference){};

TEST(Reference, ImpedanceReferenceRealisesTargetImpedance) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 20; ++trial) {
    TargetImpedance<double, 3> z;
    z.inertia = random_spd<3>(rng, 0.5);
    z.damping = random_spd<3>(rng, 0.1);
    z.stiffness = random_spd<3>(rng, 1.0);
    const Vec<double, 3> xdd_d = random_vec<3>(rng, -1, 1), ed = random_vec<3>(rng, -1, 1),
                         e = random_vec<3>(rng, -1, 1), fe = random_vec<3>(rng, -5, 5);
    const Vec<double, 3> x_star = impedance_reference_acceleration(z, xdd_d, ed, e, fe);
    // If the task accelerates at x**, (19) holds:
    // Lambda_d (xdd_d - x**) + B_d ed + K_d e = F_e.
    const Vec<double, 3> residual = z.inertia * (xdd_d - x_star) + z.damping * ed + z.stiffness * e - fe;
    CHECK(residual.norm() < 1e-10);
  }
}

TEST(Reference, PositionControlIsImpedanceInFreeSpace) {
  std::mt19937 rng(42);
  TargetImpedance<double, 2> z;
  z.inertia = Vec<double, 2>(2.0, 0.5).asDiagonal();
  z.damping = Vec<double, 2>(40.0, 5.0).asDiagonal();
  z.stiffness = Vec<double, 2>(400.0, 30.0).asDiagonal();
  Mat<double, 2, 2> kv, kp;
  position_gains_from_impedance(z, kv, kp);  // (22)
  PositionGains<double, 2> g;
  g.kv = kv.diagonal();
  g.kp = kp.diagonal();
  DOUBLES_EQUAL(20.0, g.kv(0), 1e-12);
  DOUBLES_EQUAL(60.0, g.kp(1), 1e-12);
  const Vec<double, 2> xdd_d = random_vec<2>(rng, -1, 1), ed = random_vec<2>(rng, -1, 1), e = random_vec<2>(rng, -1, 1);
  CHECK(max_abs_diff(position_reference_acceleration(g, xdd_d, ed, e),
                     impedance_reference_acceleration(z, xdd_d, ed, e, Vec<double, 2>::Zero().eval())) < 1e-12);
}

TEST(Reference, ImplicitForceControlIsImpedanceAgainstStiffEnvironment) {
  // (23): K_d (x_d - x) ~ F_eid when the robot rests on the environment; then
  // (20) and (24) agree.
  TargetImpedance<double, 1> z;
  z.inertia(0, 0) = 2.0;
  z.damping(0, 0) = 30.0;
  z.stiffness(0, 0) = 500.0;
  const Vec<double, 1> xdd_d(0.1), ed(0.2), fe(3.0);
  const Vec<double, 1> e(0.01);                      // x_d - x_e
  const Vec<double, 1> f_eid = z.stiffness * e;      // (23)
  const Vec<double, 1> a = impedance_reference_acceleration(z, xdd_d, ed, e, fe);
  const Vec<double, 1> b = implicit_force_reference_acceleration(z, xdd_d, ed, f_eid, fe);
  DOUBLES_EQUAL(a(0), b(0), 1e-12);
  // K_pfi = Lambda_d^-1: a unit force error gives 1/Lambda_d of acceleration.
  const Vec<double, 1> c = implicit_force_reference_acceleration(z, xdd_d, ed, Vec<double, 1>(f_eid(0) + 1.0), fe);
  DOUBLES_EQUAL(0.5, c(0) - b(0), 1e-12);
}
