// The Gauss-principle closed forms (Peters et al. 2005, eqs. 31-33, the
// torque-limit metric, 39-42, 44-46) against the general law of Theorem 1
// (test_gauss.cpp checks the general law against the KKT solution), and the
// damped pseudo-inverse against an SVD and across a singularity.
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

TEST_GROUP(GaussClosedForm){};

// Eqs. (31), (32), (33) and the torque-limit metric against the general law
// with u1 = u0 + C + G, for the 3-row position task and the full 6-row task.
template <int K>
static void check_end_effector_closed_forms(unsigned seed) {
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 4; ++trial) {
    PandaState s(rng);
    const Mat<double, K, 7> j = s.jacobian.template topRows<K>();
    const Vec<double, K> b = end_effector_task_b<double, K>(random_vec<K>(rng, -2, 2), s.jdot_qdot.template head<K>());
    const Vec<double, 7> u0 = null_space_posture_command<double, 7>(
        s.inertia, random_vec<7>(rng, -0.5, 0.5), s.q, s.qd, Vec<double, 7>::Constant(25), Vec<double, 7>::Constant(10));
    const Vec<double, 7> u1 = u0 + s.c_plus_g;
    Vec<double, 7> closed[4];
    resolved_acceleration_control_law<double, 7, K>(s.inertia, s.inertia_inverse, j, b, u0, s.c_plus_g, closed[0]);
    operational_space_control_law<double, 7, K>(s.inertia_inverse, j, b, u0, s.c_plus_g, closed[1]);
    identity_metric_control_law<double, 7, K>(s.inertia_inverse, j, b, u1, s.c_plus_g, closed[2]);
    torque_limit_metric_control_law<double, 7, K>(s.inertia_inverse, j, b, u1, s.c_plus_g, kPandaTorqueLimit,
                                                  closed[3]);
    for (int i = 0; i < 4; ++i) {
      Vec<double, 7> general;
      gauss_control_law<double, 7, K>(j, b, s.inertia_inverse, -s.c_plus_g,
                                      metric_inverse_sqrt<double, 7>(kMetrics[i], s.inertia, kPandaTorqueLimit), u1,
                                      general);
      CHECK_TRUE(max_abs_diff(closed[i], general) < 1e-8 * (1.0 + general.norm()));
    }
    // The metrics differ (else the comparison would prove little).
    CHECK_TRUE((closed[0] - closed[1]).norm() > 1e-3);
    CHECK_TRUE((closed[1] - closed[2]).norm() > 1e-3);
  }
}

TEST(GaussClosedForm, EndEffectorClosedFormsEqualGeneralLawPosition) { check_end_effector_closed_forms<3>(15); }
TEST(GaussClosedForm, EndEffectorClosedFormsEqualGeneralLawPose) { check_end_effector_closed_forms<6>(16); }

// Eqs. (35)-(42): impedance control, A = M_d J and b of (38), against the
// general law; and the realised acceleration obeys the target impedance (35).
TEST(GaussClosedForm, ImpedanceClosedFormsEqualGeneralLawAndRealiseTheImpedance) {
  std::mt19937 rng(17);
  PandaState s(rng);
  const Mat<double, 6, 7> j = s.jacobian;
  const Mat<double, 6, 6> md = random_spd<6>(rng, 0.5), dd = random_spd<6>(rng, 5.0), pd = random_spd<6>(rng, 50.0);
  const Vec<double, 6> fc = random_vec<6>(rng, -5, 5), xd = random_vec<6>(rng, -0.1, 0.1),
                       xdd = random_vec<6>(rng, -0.2, 0.2), xddd = random_vec<6>(rng, -1, 1),
                       x = random_vec<6>(rng, -0.1, 0.1);
  const Vec<double, 6> xdot = j * s.qd;
  const Vec<double, 6> b = impedance_task_b<double, 6>(md, dd, pd, fc, xd, xdd, xddd, x, xdot, s.jdot_qdot);
  const Mat<double, 6, 7> a = md * j;
  const Vec<double, 7> u0 = null_space_posture_command<double, 7>(
      s.inertia, Vec<double, 7>::Zero().eval(), s.q, s.qd, Vec<double, 7>::Constant(25), Vec<double, 7>::Constant(10));
  Vec<double, 7> kinematic, consistent, general;
  impedance_control_law_kinematic<double, 7, 6>(s.inertia, s.inertia_inverse, j, md, b, u0, s.c_plus_g, kinematic);
  impedance_control_law_dynamically_consistent<double, 7, 6>(s.inertia_inverse, j, md, b, u0, s.c_plus_g, consistent);
  gauss_control_law<double, 7, 6>(a, b, s.inertia_inverse, -s.c_plus_g,
                                  metric_inverse_sqrt<double, 7>(GaussMetric::inverse_inertia_squared, s.inertia,
                                                                 kPandaTorqueLimit),
                                  u0 + s.c_plus_g, general);
  CHECK_TRUE(max_abs_diff(kinematic, general) < 1e-8 * (1.0 + general.norm()));
  gauss_control_law<double, 7, 6>(a, b, s.inertia_inverse, -s.c_plus_g,
                                  metric_inverse_sqrt<double, 7>(GaussMetric::inverse_inertia, s.inertia,
                                                                 kPandaTorqueLimit),
                                  u0 + s.c_plus_g, general);
  CHECK_TRUE(max_abs_diff(consistent, general) < 1e-8 * (1.0 + general.norm()));
  // (35) through the plant: M_d (x-ddot_d - x-ddot) + D_d (x-dot_d - x-dot) + P_d (x_d - x) = F_C.
  for (const Vec<double, 7>& u : {kinematic, consistent}) {
    const Vec<double, 7> qdd = s.inertia.llt().solve(u - s.c_plus_g);
    const Vec<double, 6> x_ddot = j * qdd + s.jdot_qdot;
    const Vec<double, 6> lhs = md * (xddd - x_ddot) + dd * (xdd - xdot) + pd * (xd - x);
    CHECK_TRUE(max_abs_diff(lhs, fc) < 1e-8 * (1.0 + fc.norm()));
  }
}

// Eqs. (43)-(46): hybrid control, constraint J_phi q-ddot = -J-dot_phi q-dot
// with u1 = C + G + J_phi^T F_d (44), for three metrics.
TEST(GaussClosedForm, HybridClosedFormEqualsGeneralLaw) {
  std::mt19937 rng(18);
  PandaState s(rng);
  const Mat<double, 1, 7> j_phi = s.jacobian.row(2);  // keep the tool on a horizontal plane
  const Vec<double, 1> b_phi = -s.jdot_qdot.segment<1>(2);
  const Vec<double, 1> f_d(-15.0);  // push down with 15 N
  for (GaussMetric metric : {GaussMetric::inverse_inertia_squared, GaussMetric::inverse_inertia, GaussMetric::identity}) {
    const Mat<double, 7, 7> s_metric = metric_inverse_sqrt<double, 7>(metric, s.inertia, kPandaTorqueLimit);
    Vec<double, 7> closed, general;
    hybrid_control_law<double, 7, 1>(s.inertia_inverse, s_metric, j_phi, b_phi, f_d, s.c_plus_g, closed);
    gauss_control_law<double, 7, 1>(j_phi, b_phi, s.inertia_inverse, -s.c_plus_g, s_metric,
                                    s.c_plus_g + j_phi.transpose() * f_d, general);
    CHECK_TRUE(max_abs_diff(closed, general) < 1e-8 * (1.0 + general.norm()));
    const Vec<double, 7> qdd = s.inertia.llt().solve(closed - s.c_plus_g);
    DOUBLES_EQUAL(b_phi(0), (j_phi * qdd)(0), 1e-9);  // the constraint holds
  }
}

TEST_GROUP(PseudoInverse){};

static Eigen::MatrixXd svd_pseudo_inverse(const Eigen::MatrixXd& a, double cutoff) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  Eigen::VectorXd inv = svd.singularValues();
  for (Eigen::Index i = 0; i < inv.size(); ++i) inv(i) = inv(i) > cutoff ? 1.0 / inv(i) : 0.0;
  return svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
}

TEST(PseudoInverse, EqualsSvdForFullRankWideAndTall) {
  std::mt19937 rng(21);
  const Mat<double, 3, 7> wide = Mat<double, 3, 7>::Random();
  Mat<double, 7, 3> wide_pinv;
  LONGS_EQUAL(0, (damped_pseudo_inverse<double, 3, 7>(wide, wide_pinv)));
  CHECK_TRUE(max_abs_diff(wide_pinv, svd_pseudo_inverse(wide, 0.0)) < 1e-10);
  const Mat<double, 6, 2> tall = Mat<double, 6, 2>::Random();
  Mat<double, 2, 6> tall_pinv;
  LONGS_EQUAL(0, (damped_pseudo_inverse<double, 6, 2>(tall, tall_pinv)));
  CHECK_TRUE(max_abs_diff(tall_pinv, svd_pseudo_inverse(tall, 0.0)) < 1e-10);
  // Penrose conditions.
  CHECK_TRUE(max_abs_diff(wide * wide_pinv * wide, wide) < 1e-10);
  CHECK_TRUE(max_abs_diff(wide_pinv * wide * wide_pinv, wide_pinv) < 1e-10);
  CHECK_TRUE(max_abs_diff((wide * wide_pinv).transpose(), wide * wide_pinv) < 1e-10);
}

TEST(PseudoInverse, RankDeficientAndNonFiniteInputs) {
  // Rank 2 of 3: the lost direction is dropped, the rest is the exact pseudo-inverse.
  Mat<double, 3, 7> a = Mat<double, 3, 7>::Random();
  a.row(2) = 0.5 * a.row(0) - 2.0 * a.row(1);
  Mat<double, 7, 3> a_pinv;
  LONGS_EQUAL(1, (damped_pseudo_inverse<double, 3, 7>(a, a_pinv)));
  CHECK_TRUE(max_abs_diff(a_pinv, svd_pseudo_inverse(a, 1e-9)) < 1e-6);
  CHECK_TRUE(max_abs_diff(a * a_pinv * a, a) < 1e-7);
  // Zero and NaN: a zero result, every direction reported lost.
  LONGS_EQUAL(3, (damped_pseudo_inverse<double, 3, 7>(Mat<double, 3, 7>::Zero(), a_pinv)));
  CHECK_TRUE(a_pinv.isZero(0.0));
  a(1, 4) = std::nan("");
  LONGS_EQUAL(3, (damped_pseudo_inverse<double, 3, 7>(a, a_pinv)));
  CHECK_TRUE(a_pinv.allFinite());
}

// The gain along a direction with singular value sigma is 1/sigma above the
// cut-off eps and sigma/eps^2 below it: continuous through eps and through the
// singularity (sigma = 0, and sigma < 0 read as the mirrored posture).
TEST(PseudoInverse, GainIsContinuousAcrossTheCutOffAndTheSingularity) {
  const double eps = 1e-2;
  PseudoInverseSettings<double> settings;
  settings.relative_threshold = 0.0;
  settings.absolute_threshold = eps;
  auto gain = [&](double sigma) {
    Mat<double, 2, 3> a = Mat<double, 2, 3>::Zero();
    a(0, 0) = 1.0;
    a(1, 1) = sigma;
    Mat<double, 3, 2> p;
    damped_pseudo_inverse<double, 2, 3>(a, p, settings);
    return p(1, 1);
  };
  DOUBLES_EQUAL(1.0 / 0.5, gain(0.5), 1e-12);          // exact far from the singularity
  DOUBLES_EQUAL(1.0 / eps, gain(eps * (1 + 1e-9)), 1e-3);  // just above the cut-off
  DOUBLES_EQUAL(1.0 / eps, gain(eps * (1 - 1e-9)), 1e-3);  // just below: no jump
  DOUBLES_EQUAL(0.5 / eps, gain(0.5 * eps), 1e-9);     // the linear ramp sigma/eps^2
  DOUBLES_EQUAL(0.0, gain(0.0), 1e-15);                // zero at the singularity
  DOUBLES_EQUAL(-gain(1e-4), gain(-1e-4), 1e-12);      // odd: both sides meet at zero
}
