// A(q), b, g against the Lagrangian closed form of a 2-link arm, and CRBA
// against recursive Newton-Euler at random states.
#include <cmath>

#include <Eigen/Eigenvalues>

#include "osftde/planar_chain.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_vec;

namespace {
// Two-link arm, links of length l1, l2, masses m1, m2, centres of mass at
// c1, c2, inertias I1, I2 about them; textbook Lagrangian closed form
// (e.g. Spong, Hutchinson, Vidyasagar, sec. 7.3 with relative angles).
struct TwoLinkClosedForm {
  double l1, m1, m2, c1, c2, I1, I2, g;
  Mat<double, 2, 2> mass(const Vec<double, 2>& q) const {
    const double c = std::cos(q(1));
    Mat<double, 2, 2> a;
    a(0, 0) = m1 * c1 * c1 + I1 + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * c) + I2;
    a(0, 1) = a(1, 0) = m2 * (c2 * c2 + l1 * c2 * c) + I2;
    a(1, 1) = m2 * c2 * c2 + I2;
    return a;
  }
  Vec<double, 2> coriolis(const Vec<double, 2>& q, const Vec<double, 2>& qd) const {
    const double h = -m2 * l1 * c2 * std::sin(q(1));
    return Vec<double, 2>(h * (2 * qd(0) * qd(1) + qd(1) * qd(1)), -h * qd(0) * qd(0));
  }
  Vec<double, 2> gravity(const Vec<double, 2>& q) const {
    const double c12 = std::cos(q(0) + q(1));
    return Vec<double, 2>((m1 * c1 + m2 * l1) * g * std::cos(q(0)) + m2 * c2 * g * c12, m2 * c2 * g * c12);
  }
};

PlanarChain<double, 2> two_link_model(const TwoLinkClosedForm& c) {
  PlanarChain<double, 2> m;
  m.length = {c.l1, 0.9};
  m.mass = {c.m1, c.m2};
  m.com = {c.c1, c.c2};
  m.inertia = {c.I1, c.I2};
  m.gravity = c.g;
  return m;
}

template <int N>
void check_crba_against_rnea(const PlanarChain<double, N>& m, unsigned seed) {
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<double, N> q = random_vec<N>(rng, -kPi, kPi);
    const Vec<double, N> qd = random_vec<N>(rng, -3.0, 3.0);
    const Vec<double, N> qdd = random_vec<N>(rng, -10.0, 10.0);
    PlanarKinematics<double, N> k;
    forward_kinematics(m, q, k);
    const Mat<double, N, N> a = mass_matrix(m, k);
    // Column j of A is RNEA with q-dot = 0, q-ddot = e_j and no gravity.
    for (int j = 0; j < N; ++j) {
      const Vec<double, N> e = Vec<double, N>::Unit(j);
      CHECK(max_abs_diff(a.col(j), inverse_dynamics(m, k, Vec<double, N>::Zero().eval(), e, 0.0)) < 1e-12);
    }
    // A q-ddot + b + g = RNEA(q, q-dot, q-ddot).
    const Vec<double, N> lhs = a * qdd + nonlinear_effects(m, k, qd);
    CHECK(max_abs_diff(lhs, inverse_dynamics(m, k, qd, qdd)) < 1e-10 * (1 + lhs.norm()));
    CHECK(max_abs_diff(a, a.transpose()) < 1e-14);
    Eigen::SelfAdjointEigenSolver<Mat<double, N, N>> eig(a);
    CHECK(eig.eigenvalues().minCoeff() > 0.0);
  }
}
}  // namespace

TEST_GROUP(Dynamics){};

TEST(Dynamics, TwoLinkMatchesLagrangianClosedForm) {
  const TwoLinkClosedForm cf{0.6, 1.3, 0.8, 0.25, 0.35, 0.04, 0.02, 9.81};
  const PlanarChain<double, 2> m = two_link_model(cf);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec<double, 2> q = random_vec<2>(rng, -kPi, kPi);
    const Vec<double, 2> qd = random_vec<2>(rng, -4.0, 4.0);
    PlanarKinematics<double, 2> k;
    forward_kinematics(m, q, k);
    CHECK(max_abs_diff(mass_matrix(m, k), cf.mass(q)) < 1e-12);
    CHECK(max_abs_diff(gravity_torque(m, k), cf.gravity(q)) < 1e-12);
    const Vec<double, 2> b = inverse_dynamics(m, k, qd, Vec<double, 2>::Zero().eval(), 0.0);
    CHECK(max_abs_diff(b, cf.coriolis(q, qd)) < 1e-12);
  }
}

TEST(Dynamics, PaperArmCrbaMatchesRnea) { check_crba_against_rnea(paper_3dof_arm<double>(), 21); }

TEST(Dynamics, SevenLinkCrbaMatchesRnea) {
  PlanarChain<double, 7> m = uniform_rod_chain<double, 7>(0.3, 1.0);
  for (int i = 0; i < 7; ++i) {
    m.mass[i] = 2.0 - 0.2 * i;
    m.com[i] = 0.1 + 0.01 * i;
    m.inertia[i] = 0.01 * (i + 1);
  }
  check_crba_against_rnea(m, 22);
}

TEST(Dynamics, PowerBalanceMatchesEnergyDerivative) {
  // d/dt (T + V) = q-dot^T tau, with tau from RNEA: an energy-based check
  // independent of the recursion.
  const auto m = paper_3dof_arm<double>();
  std::mt19937 rng(23);
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, 3> q = random_vec<3>(rng, -kPi, kPi);
    const Vec<double, 3> qd = random_vec<3>(rng, -2.0, 2.0);
    const Vec<double, 3> qdd = random_vec<3>(rng, -5.0, 5.0);
    auto energy = [&](double t) {
      const Vec<double, 3> qt = q + t * qd + 0.5 * t * t * qdd;
      const Vec<double, 3> qdt = qd + t * qdd;
      PlanarKinematics<double, 3> k;
      forward_kinematics(m, qt, k);
      return mechanical_energy(m, k, qdt);
    };
    PlanarKinematics<double, 3> k;
    forward_kinematics(m, q, k);
    const double power = qd.dot(inverse_dynamics(m, k, qd, qdd));
    DOUBLES_EQUAL(power, (energy(h) - energy(-h)) / (2 * h), 1e-6 * (1 + std::abs(power)));
  }
}
