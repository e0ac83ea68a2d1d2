// The plant: energy conservation, dissipation, integration order, sensors.
#include <cmath>

#include "osftde/sim/planar_plant.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using Plant = sim::PlanarPlant<double, 3>;

TEST_GROUP(Plant){};

TEST(Plant, ConservesEnergyWithZeroTorqueAndNoFriction) {
  Plant::Config c;
  c.model = paper_3dof_arm<double>();
  Plant p(c);
  p.reset(Vec<double, 3>(0.3, 0.8, -0.4), Vec<double, 3>(0.5, -1.0, 2.0));
  const double e0 = p.energy();
  double drift = 0.0;
  for (int k = 0; k < 10000; ++k) {  // 10 s
    p.step(Vec<double, 3>::Zero());
    drift = std::max(drift, std::abs(p.energy() - e0));
  }
  // Relative to the energy scale of the motion (|E0| and the peak kinetic energy are both a few J).
  CHECK(drift / std::abs(e0) < 1e-6);
}

TEST(Plant, FrictionDissipatesEnergy) {
  Plant::Config c;
  c.model = paper_3dof_arm<double>();
  c.friction.viscous.setConstant(0.05);
  c.friction.coulomb.setConstant(0.02);
  Plant p(c);
  p.reset(Vec<double, 3>(0.3, 0.8, -0.4), Vec<double, 3>(0.5, -1.0, 2.0));
  double e_prev = p.energy();
  for (int k = 0; k < 2000; ++k) {
    p.step(Vec<double, 3>::Zero());
    const double e = p.energy();
    CHECK(e <= e_prev + 1e-9);
    e_prev = e;
  }
}

TEST(Plant, Rk4IsFourthOrder) {
  // Halving the sub-step divides the error after a fixed time by about 16.
  auto final_q = [](int substeps, double period) {
    Plant::Config c;
    c.model = paper_3dof_arm<double>();
    c.period = period;
    c.substeps = substeps;
    Plant p(c);
    p.reset(Vec<double, 3>(0.3, 0.8, -0.4), Vec<double, 3>(1.0, -1.0, 2.0));
    const int steps = static_cast<int>(std::lround(0.5 / period));
    for (int k = 0; k < steps; ++k) p.step(Vec<double, 3>(1.0, 0.5, -0.2));
    return Vec<double, 3>(p.q());
  };
  const Vec<double, 3> ref = final_q(64, 1e-2);
  const double e1 = (final_q(2, 1e-2) - ref).norm();
  const double e2 = (final_q(4, 1e-2) - ref).norm();
  CHECK(e1 / e2 > 12.0);
  CHECK(e1 / e2 < 20.0);
}

TEST(Plant, ZeroOrderHoldMatchesConstantTorqueAcceleration) {
  // Over one short period from rest the velocity change is A^-1 (tau - g) L.
  Plant::Config c;
  c.model = paper_3dof_arm<double>();
  Plant p(c);
  const Vec<double, 3> q0(0.3, 0.8, -0.4), tau(2.0, 1.0, 0.5);
  p.reset(q0);
  const Vec<double, 3> qdd = p.forward_dynamics(q0, Vec<double, 3>::Zero(), tau);
  p.step(tau);
  CHECK((p.qd() - qdd * c.period).norm() < 1e-3 * (qdd * c.period).norm());
}

TEST(Plant, EncoderQuantisationAndDifferentiatedVelocity) {
  Plant::Config c;
  c.model = paper_3dof_arm<double>();
  c.sensor.encoder_counts_per_rev = 4096;
  c.sensor.velocity_from_positions = true;
  Plant p(c);
  p.reset(Vec<double, 3>(0.3001, 0.8, -0.4), Vec<double, 3>(0.2, 0.0, 0.0));
  const double step = 2 * kPi / 4096;
  const auto m0 = p.measure();
  p.step(Vec<double, 3>::Zero());
  const auto m1 = p.measure();
  for (int i = 0; i < 3; ++i) {
    DOUBLES_EQUAL(0.0, std::remainder(m1.q(i), step), 1e-12);
    CHECK(std::abs(m1.q(i) - p.q()(i)) <= step / 2 + 1e-15);
    DOUBLES_EQUAL((m1.q(i) - m0.q(i)) / c.period, m1.qd(i), 1e-9);
  }
}
