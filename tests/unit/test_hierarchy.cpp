// Task hierarchy: dynamic consistency (eq. 7), task inertias, projector
// properties, and behaviour at a singular posture.
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "osftde/planar_tasks.hpp"
#include "osftde/task_hierarchy.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_spd;
using osftde::test::random_vec;

namespace {
constexpr int N = 6;
using H3 = TaskHierarchy<double, N, 2, 1, 2>;

// Three tasks of sizes 2, 1, 2 on a 6-link chain: end-effector position,
// end-effector orientation, and the position of the 3rd joint.
void load_tasks(H3& h, const PlanarChain<double, N>& m, const Vec<double, N>& q) {
  PlanarKinematics<double, N> k;
  forward_kinematics(m, q, k);
  const Mat<double, 3, N> j = end_effector_jacobian(k);
  h.level<0>().jacobian = j.topRows<2>();
  h.level<1>().jacobian = j.bottomRows<1>();
  Mat<double, 2, N> j_mid = Mat<double, 2, N>::Zero();
  for (int c = 0; c < 2; ++c) j_mid.col(c) = Vec2<double>(-(k.joint_position[2] - k.joint_position[c]).y(),
                                                         (k.joint_position[2] - k.joint_position[c]).x());
  h.level<2>().jacobian = j_mid;
}
void load_random_tasks(std::mt19937& rng, H3& h, const PlanarChain<double, N>& m) {
  load_tasks(h, m, random_vec<N>(rng, -kPi, kPi));
}

// Second algorithm for one level: the textbook recursion with the projector
// formed explicitly, J_i|prev = J_i N_prev(i), N_prev(i+1) = N_prev(i) - Jbar_i J_i|prev (8).
template <int M>
struct ReferenceLevel {
  Mat<double, M, N> task_consistent_jacobian;
  Mat<double, M, M> task_inertia;
  Mat<double, N, M> dynamically_consistent_inverse;
  int dropped = 0;
};
template <int M>
ReferenceLevel<M> reference_level(const Mat<double, M, N>& j, const Mat<double, N, N>& a_inv, Mat<double, N, N>& n_prev) {
  ReferenceLevel<M> r;
  r.task_consistent_jacobian = j * n_prev;
  const double scale = j.rowwise().squaredNorm().maxCoeff() * a_inv.diagonal().maxCoeff();
  const Mat<double, M, M> lambda_inverse = r.task_consistent_jacobian * a_inv * r.task_consistent_jacobian.transpose();
  // The damping rule by an eigen-decomposition every time (the hierarchy takes
  // a Cholesky fast path where no eigenvalue is below eps^2):
  // Lambda = U diag(w_i) U^T, w = 1 / max(sigma^2, eps^2), tapered by
  // s(sigma^2 / floor) below floor = sqrt(machine eps) |J|^2 |A^-1|,
  // eps^2 = max((1e-3)^2 trace, floor).
  const double floor = 1.4901161193847656e-08 * scale;
  const double eps_squared = std::max(1e-6 * lambda_inverse.trace(), floor);
  Eigen::SelfAdjointEigenSolver<Mat<double, M, M>> eig(lambda_inverse);
  Vec<double, M> w;
  for (int i = 0; i < M; ++i) {
    const double sigma_squared = eig.eigenvalues()(i);
    r.dropped += sigma_squared < eps_squared ? 1 : 0;
    w(i) = 1.0 / std::max(sigma_squared, eps_squared);
    const double x = std::max(sigma_squared, 0.0) / floor;
    if (x < 1.0) w(i) *= x * x * (3.0 - 2.0 * x);
  }
  r.task_inertia = eig.eigenvectors() * w.asDiagonal() * eig.eigenvectors().transpose();
  r.dynamically_consistent_inverse = a_inv * r.task_consistent_jacobian.transpose() * r.task_inertia;
  n_prev -= r.dynamically_consistent_inverse * r.task_consistent_jacobian;
  return r;
}
}  // namespace

TEST_GROUP(Hierarchy){};

TEST(Hierarchy, DynamicConsistencyHoldsForThreeTasks) {
  std::mt19937 rng(31);
  const auto m = uniform_rod_chain<double, N>(0.3, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    H3 h;
    load_random_tasks(rng, h, m);
    const Mat<double, N, N> a_bar = random_spd<N>(rng, 0.1);
    const Mat<double, N, N> a_bar_inv = a_bar.inverse();
    h.update(a_bar_inv);
    // (7): J_i A_bar^-1 N_prev(j)^T = 0 for i < j.
    const Mat<double, N, N> n1 = h.null_space_projector<1>();
    const Mat<double, N, N> n2 = h.null_space_projector<2>();
    CHECK(max_abs_diff(h.level<0>().jacobian * a_bar_inv * n1.transpose(), Mat<double, 2, N>::Zero()) < 1e-10);
    CHECK(max_abs_diff(h.level<0>().jacobian * a_bar_inv * n2.transpose(), Mat<double, 2, N>::Zero()) < 1e-10);
    CHECK(max_abs_diff(h.level<1>().jacobian * a_bar_inv * n2.transpose(), Mat<double, 1, N>::Zero()) < 1e-10);
    // Every task inertia is symmetric positive definite and equals (12).
    h.for_each_level([&](const auto& lvl, auto) {
      const auto& lam = lvl.task_inertia;
      CHECK(max_abs_diff(lam, lam.transpose()) < 1e-9 * lam.norm());
      using L = std::decay_t<decltype(lam)>;
      Eigen::SelfAdjointEigenSolver<L> eig(lam);
      CHECK(eig.eigenvalues().minCoeff() > 0.0);
      const L direct = (lvl.task_consistent_jacobian * a_bar_inv * lvl.task_consistent_jacobian.transpose()).inverse();
      CHECK(max_abs_diff(lam, direct) < 1e-8 * direct.norm());
      // J_i|prev(i) J_i|prev(i)^{A+} = I.
      CHECK(max_abs_diff(lvl.task_consistent_jacobian * lvl.dynamically_consistent_inverse, L::Identity()) < 1e-9);
      CHECK_EQUAL(0, lvl.damped_directions);
    });
  }
}

TEST(Hierarchy, ProjectorsAreIdempotentAndDynamicallyConsistent) {
  std::mt19937 rng(32);
  const auto m = uniform_rod_chain<double, N>(0.3, 1.0);
  H3 h;
  load_random_tasks(rng, h, m);
  const Mat<double, N, N> a_bar_inv = random_spd<N>(rng, 0.1).inverse();
  h.update(a_bar_inv);
  const Mat<double, N, N> n2 = h.null_space_projector<2>();
  CHECK(max_abs_diff(n2 * n2, n2) < 1e-10);
  // N A^-1 = A^-1 N^T: the projector is self-adjoint in the metric of A.
  CHECK(max_abs_diff(n2 * a_bar_inv, a_bar_inv * n2.transpose()) < 1e-10);
  // Five task rows on six joints leave a one-dimensional null space (trace = rank).
  const Mat<double, N, N> residual = h.residual_null_space_projector();
  CHECK(std::abs(residual.trace() - 1.0) < 1e-9);
}

// With every task of full rank jointly, the null space left by the whole
// hierarchy is that of the stacked Jacobian J, and the dynamically consistent
// projector onto it is the closed form I - A^-1 J^T (J A^-1 J^T)^-1 J.
TEST(Hierarchy, ProjectorsEqualStackedClosedForm) {
  std::mt19937 rng(35);
  const auto m = uniform_rod_chain<double, N>(0.3, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    H3 h;
    load_random_tasks(rng, h, m);
    const Mat<double, N, N> a_inv = random_spd<N>(rng, 0.1).inverse();
    h.update(a_inv);
    Mat<double, 5, N> j;
    j << h.level<0>().jacobian, h.level<1>().jacobian, h.level<2>().jacobian;
    const Mat<double, N, N> closed =
        Mat<double, N, N>::Identity() - a_inv * j.transpose() * (j * a_inv * j.transpose()).inverse() * j;
    for (int dropped : {h.level<0>().damped_directions, h.level<1>().damped_directions,
                        h.level<2>().damped_directions})
      CHECK_EQUAL(0, dropped);  // the closed form below assumes full rank
    const Mat<double, N, N> residual = h.residual_null_space_projector();
    CHECK(max_abs_diff(residual, closed) < 1e-8);
    // The control path's matrix-free N^T f.
    const Vec<double, N> f = random_vec<N>(rng, -10.0, 10.0);
    CHECK(max_abs_diff(h.residual_null_space_projector_transpose_times(f), closed.transpose() * f) < 1e-7);
    // The same closed form for the higher levels alone: N_prev(2) from J_1,
    // N_prev(3) from [J_1; J_2]. J_i|prev(i), which update() forms without any
    // projector, must be J_i N_prev(i), and the level-wise N_prev(i)^T f must match.
    const Mat<double, 2, N> j1 = h.level<0>().jacobian;
    const Mat<double, 3, N> j12 = j.topRows<3>();
    const Mat<double, N, N> closed2 =
        Mat<double, N, N>::Identity() - a_inv * j1.transpose() * (j1 * a_inv * j1.transpose()).inverse() * j1;
    const Mat<double, N, N> closed3 =
        Mat<double, N, N>::Identity() - a_inv * j12.transpose() * (j12 * a_inv * j12.transpose()).inverse() * j12;
    CHECK(max_abs_diff(h.level<0>().task_consistent_jacobian, h.level<0>().jacobian) == 0.0);
    CHECK(max_abs_diff(h.level<1>().task_consistent_jacobian, h.level<1>().jacobian * closed2) < 1e-9);
    CHECK(max_abs_diff(h.level<2>().task_consistent_jacobian, h.level<2>().jacobian * closed3) < 1e-9);
    CHECK(max_abs_diff(h.null_space_projector<2>(), closed3) < 1e-8);
    CHECK(max_abs_diff(h.null_space_projector_transpose_times<0>(f), f) == 0.0);
    CHECK(max_abs_diff(h.null_space_projector_transpose_times<1>(f), closed2.transpose() * f) < 1e-7);
    CHECK(max_abs_diff(h.null_space_projector_transpose_times<2>(f), closed3.transpose() * f) < 1e-7);
  }
}

// The hierarchy never forms N_prev(i) (it uses (8) unrolled). On the
// stretched 6-link chain the position task loses a direction, so a higher
// level's task inertia comes from the pseudo-inverse fallback; every level must
// still equal the explicit-projector recursion.
TEST(Hierarchy, MatchesTheExplicitProjectorRecursionWhenAHigherLevelDropsADirection) {
  std::mt19937 rng(36);
  const auto m = uniform_rod_chain<double, N>(0.3, 1.0);
  for (const double bend : {0.0, 0.3}) {  // stretched (level 0 drops one direction), then bent
    Vec<double, N> q = Vec<double, N>::Zero();
    q(0) = 0.4;
    q(3) = bend;
    H3 h;
    load_tasks(h, m, q);
    const Mat<double, N, N> a_inv = random_spd<N>(rng, 0.1).inverse();
    h.update(a_inv);
    Mat<double, N, N> n_prev = Mat<double, N, N>::Identity();
    const auto r0 = reference_level<2>(h.level<0>().jacobian, a_inv, n_prev);
    const auto r1 = reference_level<1>(h.level<1>().jacobian, a_inv, n_prev);
    const auto r2 = reference_level<2>(h.level<2>().jacobian, a_inv, n_prev);
    if (bend == 0.0) CHECK_EQUAL(1, h.level<0>().damped_directions);
    else CHECK_EQUAL(0, h.level<0>().damped_directions);
    CHECK_EQUAL(r0.dropped, h.level<0>().damped_directions);
    CHECK_EQUAL(r1.dropped, h.level<1>().damped_directions);
    CHECK_EQUAL(r2.dropped, h.level<2>().damped_directions);
    auto same = [](const auto& ours, const auto& ref) {
      CHECK(max_abs_diff(ours.task_consistent_jacobian, ref.task_consistent_jacobian) < 1e-9);
      CHECK(max_abs_diff(ours.task_inertia, ref.task_inertia) < 1e-8 * (1.0 + ref.task_inertia.norm()));
      CHECK(max_abs_diff(ours.dynamically_consistent_inverse, ref.dynamically_consistent_inverse) < 1e-8);
    };
    same(h.level<0>(), r0);
    same(h.level<1>(), r1);
    same(h.level<2>(), r2);
    CHECK(max_abs_diff(h.residual_null_space_projector(), n_prev) < 1e-9);
  }
}

TEST(Hierarchy, IdentityMetricGivesMoorePenroseProjector) {
  std::mt19937 rng(33);
  const auto m = uniform_rod_chain<double, N>(0.3, 1.0);
  H3 h;
  load_random_tasks(rng, h, m);
  h.update(Mat<double, N, N>::Identity());
  const Mat<double, 2, N> j1 = h.level<0>().jacobian;
  const Mat<double, N, 2> pinv = j1.transpose() * (j1 * j1.transpose()).inverse();
  CHECK(max_abs_diff(h.null_space_projector<1>(), Mat<double, N, N>::Identity() - pinv * j1) < 1e-12);
}

TEST(Hierarchy, TaskWithNoRemainingFreedomIsDampedNotInverted) {
  // Paper arm: (x, y) and phi use all three joints; a fourth task (a joint
  // angle) has nothing left. Its task inertia must be zero (round-off below
  // the floor gets no weight), not 1/round-off nor the damping's 1/eps^2.
  const auto m = paper_3dof_arm<double>();
  PlanarKinematics<double, 3> k;
  forward_kinematics(m, Vec<double, 3>(0.4, 0.9, 0.5), k);
  const Mat<double, 3, 3> j = end_effector_jacobian(k);
  TaskHierarchy<double, 3, 2, 1, 1> h;
  h.level<0>().jacobian = j.topRows<2>();
  h.level<1>().jacobian = j.bottomRows<1>();
  h.level<2>().jacobian = Mat<double, 1, 3>(0.0, 1.0, 0.0);
  PlanarKinematics<double, 3> k2 = k;
  h.update(mass_matrix(m, k2).inverse());
  CHECK_EQUAL(0, h.level<0>().damped_directions);
  CHECK_EQUAL(0, h.level<1>().damped_directions);
  CHECK_EQUAL(1, h.level<2>().damped_directions);
  const Mat<double, 3, 3> a_inv = mass_matrix(m, k2).inverse();
  const double floor = 1.4901161193847656e-08 * a_inv.diagonal().maxCoeff();  // |J_2|^2 = 1
  const Mat<double, 1, 1> lambda_inverse =
      h.level<2>().task_consistent_jacobian * a_inv * h.level<2>().task_consistent_jacobian.transpose();
  CHECK(lambda_inverse(0, 0) < 1e-20);  // round-off: the task has no freedom left
  // Its weight is the smoothstep x^2 (3 - 2 x) / floor of the level's own
  // round-off residue x = lambda^-1 / floor, which differs from the one
  // recomputed here by round-off (on aarch64 the fused multiply-adds give
  // other bits): bounded by the residue's bound, not compared bit for bit.
  const double x_bound = 1e-20 / floor;
  CHECK(h.level<2>().task_inertia(0, 0) >= 0.0);
  CHECK(h.level<2>().task_inertia(0, 0) <= 3.0 * x_bound * x_bound / floor);
  CHECK(std::abs(h.level<2>().task_inertia(0, 0)) < 1e-20);
  CHECK((h.level<2>().task_consistent_jacobian.transpose() * h.level<2>().task_inertia).norm() < 1e-20);
  CHECK(h.level<2>().dynamically_consistent_inverse.allFinite());
  DOUBLES_EQUAL(0.0, h.level<2>().conditioning, 1e-12);
  CHECK(h.level<0>().conditioning > 1e-3);  // far from singular
}

namespace {
// The paper arm's two tasks (end-effector position, then orientation) at q, with its own A(q).
TaskHierarchy<double, 3, 2, 1> paper_arm_hierarchy(const PlanarChain<double, 3>& m, const Vec<double, 3>& q,
                                                  PlanarKinematics<double, 3>& k) {
  forward_kinematics(m, q, k);
  const Mat<double, 3, 3> j = end_effector_jacobian(k);
  TaskHierarchy<double, 3, 2, 1> h;
  h.level<0>().jacobian = j.topRows<2>();
  h.level<1>().jacobian = j.bottomRows<1>();
  h.update(mass_matrix(m, k).inverse());
  return h;
}
}  // namespace

TEST(Hierarchy, StaysBoundedOnBothSidesOfTheStretchedSingularity) {
  // The end-effector position task of the paper arm loses rank when the arm is
  // stretched (q1 = q2 = 0). Approach it from both sides and sit on it.
  const auto m = paper_3dof_arm<double>();
  double largest_finite = 0.0;
  for (double e : {-1e-2, -1e-4, -1e-7, 0.0, 1e-7, 1e-4, 1e-2}) {
    PlanarKinematics<double, 3> k;
    const TaskHierarchy<double, 3, 2, 1> h = paper_arm_hierarchy(m, Vec<double, 3>(0.3, e, e), k);
    const Mat<double, 3, 3> j = end_effector_jacobian(k);
    CHECK(h.level<0>().task_inertia.allFinite());
    CHECK(h.level<1>().task_inertia.allFinite());
    CHECK(h.level<0>().dynamically_consistent_inverse.allFinite());
    if (std::abs(e) <= 1e-7) {
      CHECK(h.level<0>().damped_directions >= 1);  // the radial direction is lost
    } else if (std::abs(e) >= 1e-2) {
      CHECK_EQUAL(0, h.level<0>().damped_directions);
    }
    if (h.level<0>().damped_directions == 0)
      largest_finite = std::max(largest_finite, h.level<0>().task_inertia.norm());
    // Bounded: never more than the damping allows, 1 / eps^2 with
    // eps^2 = (1e-3)^2 trace(J A^-1 J^T) (the floor does not act here).
    const Mat<double, 3, 3> a_inv = mass_matrix(m, k).inverse();
    const Mat<double, 2, 3> j0 = j.topRows<2>();
    const double eps_squared = 1e-6 * (j0 * a_inv * j0.transpose()).trace();
    const double largest_eigenvalue =
        Eigen::SelfAdjointEigenSolver<Mat<double, 2, 2>>(h.level<0>().task_inertia).eigenvalues().maxCoeff();
    CHECK(largest_eigenvalue <= (1.0 + 1e-9) / eps_squared);
  }
  CHECK(largest_finite > 10.0);  // it does grow towards the singularity
}

// Through the stretched singularity the level's torque per unit task
// acceleration, J_0^T Lambda_0 a, is continuous (the damping starts without a
// jump) and falls to zero along the lost direction at the singular posture.
// A truncating inverse (1/sigma^2 above a cut-off, 0 below) fails both: it
// jumps from its largest value to zero at the cut-off.
TEST(Hierarchy, TorqueIsContinuousThroughTheStretchedSingularity) {
  const auto m = paper_3dof_arm<double>();
  const Vec2<double> a(0.3, 1.0);  // a task acceleration with a radial part
  double largest = 0.0, largest_jump = 0.0, at_singularity = -1.0, min_conditioning = 1.0;
  Vec<double, 3> previous = Vec<double, 3>::Zero();
  constexpr int kSteps = 4001;
  for (int s = 0; s < kSteps; ++s) {
    const double e = -0.02 + 0.04 * s / (kSteps - 1);  // q2 = q3 = e, through 0
    PlanarKinematics<double, 3> k;
    const TaskHierarchy<double, 3, 2, 1> h = paper_arm_hierarchy(m, Vec<double, 3>(0.3, e, e), k);
    const Vec<double, 3> tau = h.level<0>().task_consistent_jacobian.transpose() * (h.level<0>().task_inertia * a);
    CHECK(tau.allFinite());
    largest = std::max(largest, tau.norm());
    if (s > 0) largest_jump = std::max(largest_jump, (tau - previous).norm());
    if (s == (kSteps - 1) / 2) {
      at_singularity = tau.norm();
      CHECK(h.level<0>().damped_directions == 1);
    }
    min_conditioning = std::min(min_conditioning, h.level<0>().conditioning);
    previous = tau;
  }
  std::printf("  largest %.4g, largest jump %.4g, at the singularity %.4g, min conditioning %.3g\n", largest,
              largest_jump, at_singularity, min_conditioning);
  CHECK(largest > 20.0);                 // the radial torque does grow near the singularity
  CHECK(largest_jump < 0.1 * largest);   // but without a jump between neighbouring postures (1e-5 rad apart)
  CHECK(min_conditioning < 1e-6);        // telemetry shows the damping
  // On the singular posture only the tangential part remains: the torque is
  // that of the non-singular direction, small against the peak.
  CHECK(at_singularity >= 0.0 && at_singularity < 0.05 * largest);
}
