// The Gauss-principle laws (Peters et al. 2005): the general law of Theorem 1
// against a direct solution of the constrained least-squares problem (KKT
// system, no pseudo-inverse, no matrix square root), Theorem 3, the closed
// forms (eqs. 18, 22-24) against the general law; the other closed forms and
// the damped pseudo-inverse in test_gauss_closed_forms.cpp, the controllers in
// test_gauss_controllers.cpp.
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <Eigen/SVD>

#include "osftde/gauss.hpp"
#include "osftde/planar_chain.hpp"
#include "gauss_test_state.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_spd;
using osftde::test::random_vec;
using osftde::test::PandaState;
using osftde::test::kMetrics;
using osftde::test::kPandaTorqueLimit;

namespace {


// N itself (not N^-1/2) for the KKT reference.
template <int N>
Mat<double, N, N> metric_matrix(GaussMetric metric, const Mat<double, N, N>& inertia, const Vec<double, N>& tau_max) {
  const Mat<double, N, N> minv = inertia.inverse();
  switch (metric) {
    case GaussMetric::inverse_inertia_squared: return minv * minv;
    case GaussMetric::inverse_inertia: return minv;
    case GaussMetric::identity: return Mat<double, N, N>::Identity();
    case GaussMetric::inverse_torque_limit: return tau_max.cwiseInverse().asDiagonal();
  }
  return Mat<double, N, N>::Identity();
}

// min (u - u1)^T W (u - u1) subject to A M^-1 (D u + F) = b, solved as its KKT
// system [2W  G^T; G  0] [u; mu] = [2 W u1; b - A M^-1 F], G = A M^-1 D.
Eigen::VectorXd kkt_command(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const Eigen::MatrixXd& minv,
                            const Eigen::VectorXd& f, const Eigen::MatrixXd& d, const Eigen::MatrixXd& w,
                            const Eigen::VectorXd& u1) {
  const Eigen::Index p = d.cols(), k = a.rows();
  const Eigen::MatrixXd g = a * minv * d;
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(p + k, p + k);
  kkt.topLeftCorner(p, p) = 2.0 * w;
  kkt.topRightCorner(p, k) = g.transpose();
  kkt.bottomLeftCorner(k, p) = g;
  Eigen::VectorXd rhs(p + k);
  rhs.head(p) = 2.0 * w * u1;
  rhs.tail(k) = b - a * minv * f;
  return kkt.fullPivLu().solve(rhs).head(p);
}

}  // namespace

TEST_GROUP(GaussLaw){};

// Theorem 1 (eq. 6) and its u1 form (eq. 12): u minimises (u - u1)^T N (u - u1)
// under the task, checked for every metric against the KKT solution.
TEST(GaussLaw, GeneralLawIsTheConstrainedMinimumForEveryMetric) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const Mat<double, 7, 7> m = random_spd<7>(rng, 0.2);
    const Mat<double, 7, 7> minv = m.inverse();
    const Mat<double, 3, 7> a = Mat<double, 3, 7>::Random();
    const Vec<double, 3> b = random_vec<3>(rng, -2, 2);
    const Vec<double, 7> f = random_vec<7>(rng, -5, 5);
    const Vec<double, 7> tau_max = random_vec<7>(rng, 5, 90);
    const Vec<double, 7> u1 = trial == 0 ? Vec<double, 7>::Zero().eval() : random_vec<7>(rng, -3, 3);
    for (GaussMetric metric : kMetrics) {
      Vec<double, 7> u;
      const int damped = gauss_control_law<double, 7, 3>(a, b, minv, f, metric_inverse_sqrt<double, 7>(metric, m, tau_max),
                                                         u1, u);
      LONGS_EQUAL(0, damped);
      const Eigen::VectorXd reference =
          kkt_command(a, b, minv, f, Eigen::MatrixXd::Identity(7, 7), metric_matrix<7>(metric, m, tau_max), u1);
      CHECK_TRUE(max_abs_diff(u, reference) < 1e-8 * (1.0 + reference.norm()));
    }
  }
}

// Theorem 3: for any joint-space command u1 the task A q-ddot = b is met
// exactly by the plant (exact model), and u1 only moves u within the task's
// null space.
TEST(GaussLaw, Theorem3TaskMetForAnyJointSpaceCommand) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 4; ++trial) {
    PandaState s(rng);
    const Mat<double, 3, 7> a = s.jacobian.topRows<3>();
    const Vec<double, 3> b = random_vec<3>(rng, -3, 3);
    const Vec<double, 7> f = -s.c_plus_g;
    for (GaussMetric metric : kMetrics) {
      const Mat<double, 7, 7> s_metric = metric_inverse_sqrt<double, 7>(metric, s.inertia, kPandaTorqueLimit);
      Vec<double, 7> u_zero;
      gauss_control_law<double, 7, 3>(a, b, s.inertia_inverse, f, s_metric, Vec<double, 7>::Zero().eval(), u_zero);
      for (int j = 0; j < 3; ++j) {
        const Vec<double, 7> u1 = random_vec<7>(rng, -50, 50);
        Vec<double, 7> u;
        gauss_control_law<double, 7, 3>(a, b, s.inertia_inverse, f, s_metric, u1, u);
        // Plant: M q-ddot = u + F, by the RNEA-built model.
        const Vec<double, 7> qdd = s.inertia.llt().solve(u + f);
        CHECK_TRUE(max_abs_diff(a * qdd, b) < 1e-9 * (1.0 + b.norm()));
        CHECK_TRUE((u - u_zero).norm() > 1e-3);  // u1 did change the command...
        CHECK_TRUE((a * s.inertia_inverse * (u - u_zero)).norm() < 1e-9 * (u - u_zero).norm());  // ...in the null space
      }
    }
  }
}

// Eq. (18): with A = I the law is M b + C + G whatever the metric and u1.
TEST(GaussLaw, InverseDynamicsLawIsMetricAndCommandIndependent) {
  std::mt19937 rng(13);
  PandaState s(rng);
  const Vec<double, 7> kp = Vec<double, 7>::Constant(100), kd = Vec<double, 7>::Constant(20);
  const Vec<double, 7> b = joint_task_acceleration<double, 7>(random_vec<7>(rng, -1, 1), random_vec<7>(rng, -1, 1),
                                                             random_vec<7>(rng, -1, 1), s.q, s.qd, kp, kd);
  const Vec<double, 7> closed = inverse_dynamics_control_law<double, 7>(s.inertia, s.c_plus_g, b);
  // Independent: the same torque from recursive Newton-Euler with q-ddot = b.
  CHECK_TRUE(max_abs_diff(closed, inverse_dynamics(s.model, s.kin, s.qd, b)) < 1e-9);
  for (GaussMetric metric : kMetrics) {
    Vec<double, 7> u;
    gauss_control_law<double, 7, 7>(Mat<double, 7, 7>::Identity(), b, s.inertia_inverse, -s.c_plus_g,
                                    metric_inverse_sqrt<double, 7>(metric, s.inertia, kPandaTorqueLimit),
                                    random_vec<7>(rng, -30, 30), u);
    CHECK_TRUE(max_abs_diff(u, closed) < 1e-8 * (1.0 + closed.norm()));
  }
}

// Eqs. (20)-(24): an overactuated arm D u = M q-ddot + C + G.
TEST(GaussLaw, OveractuatedLawEqualsGeneralLawAndMeetsTheTrajectory) {
  std::mt19937 rng(14);
  const PlanarChain<double, 2> arm = uniform_rod_chain<double, 2>(0.4, 1.5);
  PlanarKinematics<double, 2> kin;
  const Vec<double, 2> q(0.4, 0.9), qd(0.3, -0.5);
  forward_kinematics(arm, q, kin);
  const Mat<double, 2, 2> m = mass_matrix(arm, kin);
  const Vec<double, 2> c_plus_g = nonlinear_effects(arm, kin, qd);
  const double l = 0.05;  // moment arm [m], eq. (21)
  Mat<double, 2, 4> d;
  d << -l, l, 0, 0, 0, 0, -l, l;
  Mat<double, 4, 2> d_pinv;
  LONGS_EQUAL(0, (damped_pseudo_inverse<double, 2, 4>(d, d_pinv)));
  const Vec<double, 2> b = random_vec<2>(rng, -2, 2);
  const Vec<double, 4> closed = overactuated_inverse_dynamics_control_law<double, 2, 4>(d_pinv, m, c_plus_g, b);
  Vec<double, 4> u;
  gauss_control_law_actuated<double, 2, 2, 4>(Mat<double, 2, 2>::Identity(), b, m.inverse(), -c_plus_g, d,
                                              Mat<double, 4, 4>::Identity(), Vec<double, 4>::Zero().eval(), u);
  CHECK_TRUE(max_abs_diff(u, closed) < 1e-9 * closed.norm());
  CHECK_TRUE(max_abs_diff(m.inverse() * (d * closed - c_plus_g), b) < 1e-9);  // q-ddot = b
  const Eigen::VectorXd reference = kkt_command(Eigen::MatrixXd::Identity(2, 2), b, m.inverse(), -c_plus_g, d,
                                                Eigen::MatrixXd::Identity(4, 4), Eigen::VectorXd::Zero(4));
  CHECK_TRUE(max_abs_diff(closed, reference) < 1e-9 * closed.norm());
  // Opposing muscles share the load: each pair pulls equal and opposite.
  DOUBLES_EQUAL(-closed(0), closed(1), 1e-9 * closed.norm());
}
