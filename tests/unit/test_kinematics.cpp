// Jacobians and J-dot q-dot against finite differences of forward kinematics.
#include <cmath>

#include "osftde/planar_chain.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_vec;

namespace {
template <int N>
Vec<double, 3> pose_at(const PlanarChain<double, N>& m, const Vec<double, N>& q) {
  PlanarKinematics<double, N> k;
  forward_kinematics(m, q, k);
  return end_effector_pose(k);
}
template <int N>
Mat<double, 3, N> jacobian_at(const PlanarChain<double, N>& m, const Vec<double, N>& q) {
  PlanarKinematics<double, N> k;
  forward_kinematics(m, q, k);
  return end_effector_jacobian(k);
}

template <int N>
void check_jacobian_against_finite_differences(const PlanarChain<double, N>& m, unsigned seed) {
  std::mt19937 rng(seed);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<double, N> q = random_vec<N>(rng, -kPi, kPi);
    Mat<double, 3, N> fd;
    for (int j = 0; j < N; ++j) {
      Vec<double, N> dq = Vec<double, N>::Zero();
      dq(j) = h;
      fd.col(j) = (pose_at(m, Vec<double, N>(q + dq)) - pose_at(m, Vec<double, N>(q - dq))) / (2 * h);
    }
    CHECK(max_abs_diff(jacobian_at(m, q), fd) < 1e-8);
  }
}

template <int N>
void check_jdot_qdot_against_finite_differences(const PlanarChain<double, N>& m, unsigned seed) {
  std::mt19937 rng(seed);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<double, N> q = random_vec<N>(rng, -kPi, kPi);
    const Vec<double, N> qd = random_vec<N>(rng, -2.0, 2.0);
    // d/dt J(q(t)) along q-dot, times q-dot.
    const Vec<double, 3> fd =
        (jacobian_at(m, Vec<double, N>(q + h * qd)) - jacobian_at(m, Vec<double, N>(q - h * qd))) / (2 * h) * qd;
    PlanarKinematics<double, N> k;
    forward_kinematics(m, q, k);
    CHECK(max_abs_diff(end_effector_jdot_qdot(m, k, qd), fd) < 1e-6);
  }
}
}  // namespace

TEST_GROUP(Kinematics){};

TEST(Kinematics, TwoLinkForwardKinematicsMatchesClosedForm) {
  PlanarChain<double, 2> m = uniform_rod_chain<double, 2>(0.7, 1.0);
  m.length[1] = 0.4;
  const Vec<double, 2> q(0.3, -1.1);
  const Vec<double, 3> x = pose_at(m, q);
  DOUBLES_EQUAL(0.7 * std::cos(0.3) + 0.4 * std::cos(0.3 - 1.1), x(0), 1e-14);
  DOUBLES_EQUAL(0.7 * std::sin(0.3) + 0.4 * std::sin(0.3 - 1.1), x(1), 1e-14);
  DOUBLES_EQUAL(0.3 - 1.1, x(2), 1e-14);
}

TEST(Kinematics, PaperArmJacobianMatchesFiniteDifferences) {
  check_jacobian_against_finite_differences(paper_3dof_arm<double>(), 1);
}

TEST(Kinematics, SevenLinkJacobianMatchesFiniteDifferences) {
  PlanarChain<double, 7> m = uniform_rod_chain<double, 7>(0.3, 1.0);
  for (int i = 0; i < 7; ++i) m.length[i] = 0.2 + 0.05 * i;
  check_jacobian_against_finite_differences(m, 2);
}

TEST(Kinematics, PaperArmJdotQdotMatchesFiniteDifferences) {
  check_jdot_qdot_against_finite_differences(paper_3dof_arm<double>(), 3);
}

TEST(Kinematics, TwelveLinkJdotQdotMatchesFiniteDifferences) {
  check_jdot_qdot_against_finite_differences(uniform_rod_chain<double, 12>(0.1, 0.5), 4);
}
