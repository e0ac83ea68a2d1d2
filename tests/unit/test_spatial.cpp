// Spatial chains: the planar special case against the planar model, and the
// Panda (and a chain with prismatic joints) against finite differences and
// against each other (CRBA vs RNEA, power balance).
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "osftde/models/panda.hpp"
#include "osftde/models/planar_as_spatial.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/spatial_chain.hpp"
#include "panda_instances.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_vec;

namespace {
// A 5-joint chain mixing revolute and prismatic joints with skewed axes.
SpatialChain<double, 5> mixed_chain() {
  SpatialChain<double, 5> m;
  const JointType types[5] = {JointType::revolute, JointType::prismatic, JointType::revolute, JointType::prismatic,
                              JointType::revolute};
  std::mt19937 rng(71);
  for (int i = 0; i < 5; ++i) {
    m.type[i] = types[i];
    m.tree_rotation[i] = Eigen::AngleAxisd(0.3 * (i + 1), Vec3<double>(1, 0.5 * i, 0.2).normalized()).toRotationMatrix();
    m.tree_translation[i] = random_vec<3>(rng, -0.2, 0.3);
    m.axis[i] = random_vec<3>(rng, -1, 1).normalized();
    m.mass[i] = 0.5 + i;
    m.com[i] = random_vec<3>(rng, -0.1, 0.1);
    const Mat3<double> b = Mat3<double>::Random();
    m.inertia[i] = 0.01 * (b * b.transpose() + Mat3<double>::Identity());
  }
  m.tool_translation = Vec3<double>(0.05, 0.02, 0.1);
  return m;
}

template <int N>
void check_jacobian_and_jdot(const SpatialChain<double, N>& m, unsigned seed) {
  std::mt19937 rng(seed);
  const double h = 1e-6;
  auto kin = [&](const Vec<double, N>& q) {
    SpatialKinematics<double, N> k;
    forward_kinematics(m, q, k);
    return k;
  };
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, N> q = random_vec<N>(rng, -2.0, 2.0);
    const Vec<double, N> qd = random_vec<N>(rng, -1.5, 1.5);
    const auto k = kin(q);
    const Mat<double, 6, N> j = tool_jacobian(m, k);
    Mat<double, 6, N> fd;
    for (int c = 0; c < N; ++c) {
      const Vec<double, N> dq = h * Vec<double, N>::Unit(c);
      const auto kp = kin(Vec<double, N>(q + dq)), km = kin(Vec<double, N>(q - dq));
      fd.template block<3, 1>(0, c) = (kp.tool_position - km.tool_position) / (2 * h);
      const Eigen::AngleAxisd d(kp.tool_rotation * km.tool_rotation.transpose());
      fd.template block<3, 1>(3, c) = d.angle() * d.axis() / (2 * h);
    }
    CHECK(max_abs_diff(j, fd) < 1e-7);
    const Vec<double, 6> jdqd_fd =
        (tool_jacobian(m, kin(Vec<double, N>(q + h * qd))) - tool_jacobian(m, kin(Vec<double, N>(q - h * qd)))) /
        (2 * h) * qd;
    CHECK(max_abs_diff(tool_jdot_qdot(m, k, qd), jdqd_fd) < 1e-6);
  }
}

template <int N>
void check_dynamics(const SpatialChain<double, N>& m, unsigned seed) {
  std::mt19937 rng(seed);
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, N> q = random_vec<N>(rng, -2.0, 2.0);
    const Vec<double, N> qd = random_vec<N>(rng, -2.0, 2.0);
    const Vec<double, N> qdd = random_vec<N>(rng, -5.0, 5.0);
    SpatialKinematics<double, N> k;
    forward_kinematics(m, q, k);
    const Mat<double, N, N> a = mass_matrix(m, k);
    for (int j = 0; j < N; ++j)
      CHECK(max_abs_diff(a.col(j), inverse_dynamics(m, k, Vec<double, N>::Zero().eval(),
                                                    Vec<double, N>::Unit(j).eval(), 0.0)) < 1e-12);
    const Vec<double, N> lhs = a * qdd + nonlinear_effects(m, k, qd);
    CHECK(max_abs_diff(lhs, inverse_dynamics(m, k, qd, qdd)) < 1e-10 * (1 + lhs.norm()));
    Eigen::SelfAdjointEigenSolver<Mat<double, N, N>> eig(a);
    CHECK(eig.eigenvalues().minCoeff() > 0.0);
    // Power balance: d/dt (T + V) = q-dot^T tau along q(t) = q + t qd + t^2/2 qdd.
    auto energy = [&](double t) {
      SpatialKinematics<double, N> kt;
      forward_kinematics(m, Vec<double, N>(q + t * qd + 0.5 * t * t * qdd), kt);
      return mechanical_energy(m, kt, Vec<double, N>(qd + t * qdd));
    };
    const double power = qd.dot(inverse_dynamics(m, k, qd, qdd));
    DOUBLES_EQUAL(power, (energy(h) - energy(-h)) / (2 * h), 1e-6 * (1 + std::abs(power)));
  }
}
}  // namespace

TEST_GROUP(Spatial){};

TEST(Spatial, PlanarSpecialCaseMatchesPlanarModel) {
  PlanarChain<double, 4> p = uniform_rod_chain<double, 4>(0.4, 1.0);
  p.mass[1] = 2.0;
  p.com[2] = 0.1;
  const SpatialChain<double, 4> s = models::planar_as_spatial(p);
  std::mt19937 rng(72);
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, 4> q = random_vec<4>(rng, -kPi, kPi);
    const Vec<double, 4> qd = random_vec<4>(rng, -2, 2);
    PlanarKinematics<double, 4> kp;
    forward_kinematics(p, q, kp);
    SpatialKinematics<double, 4> ks;
    forward_kinematics(s, q, ks);
    CHECK(max_abs_diff(ks.tool_position.head<2>(), kp.joint_position[4]) < 1e-14);
    CHECK(max_abs_diff(mass_matrix(s, ks), mass_matrix(p, kp)) < 1e-12);
    CHECK(max_abs_diff(nonlinear_effects(s, ks, qd), nonlinear_effects(p, kp, qd)) < 1e-12);
    const Mat<double, 6, 4> js = tool_jacobian(s, ks);
    const Mat<double, 3, 4> jp = end_effector_jacobian(kp);
    CHECK(max_abs_diff(js.topRows<2>(), jp.topRows<2>()) < 1e-14);
    CHECK(max_abs_diff(js.row(5), jp.row(2)) < 1e-14);
  }
}

TEST(Spatial, PandaJacobianAndJdotMatchFiniteDifferences) { check_jacobian_and_jdot(models::panda<double>(), 73); }

TEST(Spatial, PandaDynamicsAreConsistent) { check_dynamics(models::panda<double>(), 74); }

TEST(Spatial, MixedPrismaticChainJacobianAndJdot) { check_jacobian_and_jdot(mixed_chain(), 75); }

TEST(Spatial, MixedPrismaticChainDynamicsAreConsistent) { check_dynamics(mixed_chain(), 76); }

TEST(Spatial, PandaAtZeroPostureMatchesPublishedGeometry) {
  // q = 0: flange at x = 0.088, z = 0.333 + 0.316 + 0.384 - 0.107 = 0.926 (the
  // last frame points down), the usual Panda home geometry.
  SpatialKinematics<double, 7> k;
  forward_kinematics(models::panda<double>(), Vec<double, 7>::Zero().eval(), k);
  DOUBLES_EQUAL(0.088, k.tool_position.x(), 1e-12);
  DOUBLES_EQUAL(0.0, k.tool_position.y(), 1e-12);
  DOUBLES_EQUAL(0.926, k.tool_position.z(), 1e-12);
}

#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"

TEST(Spatial, OsfOnPandaRealisesPositionOrientationAndPostureAccelerations) {
  // Three levels on the Panda (3 + 3 rows, then the posture in what is left):
  // with the exact model the two operational tasks reach x-ddot = x** exactly,
  // checked through A^-1 (Gamma - b - g) and the kinematics.
  using Panda = SpatialChain<double, 7>;
  using Osf = OsfController<Panda, ToolPositionTask, ToolOrientationTask, JointPostureTask<7>>;
  const Panda m = models::panda<double>();
  Osf::Config c{m, m, {}, Vec<double, 7>::Constant(1e6)};
  std::apply([](auto&... g) { ((g.kp.setConstant(50.0), g.kv.setConstant(10.0)), ...); }, c.gains);
  Osf osf(c);
  std::mt19937 rng(77);
  for (int trial = 0; trial < 10; ++trial) {
    JointMeasurement<double, 7> meas;
    meas.q = random_vec<7>(rng, -1.0, 1.0);
    meas.qd = random_vec<7>(rng, -0.5, 0.5);
    Osf::References refs;
    std::get<0>(refs).position = random_vec<3>(rng, -0.5, 0.5);
    std::get<0>(refs).acceleration = random_vec<3>(rng, -1, 1);
    std::get<1>(refs).position = random_vec<3>(rng, -1, 1);
    std::get<1>(refs).velocity = random_vec<3>(rng, -1, 1);
    const auto out = osf.step(meas, refs);
    CHECK(!is_fault(out.status));
    SpatialTaskContext<double, 7> ctx;
    update_task_context(m, meas.q, meas.qd, true, ctx);
    const Vec<double, 7> qdd =
        mass_matrix(m, ctx.kin).llt().solve(out.torque - nonlinear_effects(m, ctx.kin, meas.qd));
    const Vec<double, 6> xdd = ctx.jacobian * qdd + ctx.jdot_qdot;
    const auto& g0 = std::get<0>(c.gains);
    const Vec<double, 3> x_star_pos = std::get<0>(refs).acceleration +
                                      g0.kv.cwiseProduct(-ctx.jacobian.topRows<3>() * meas.qd) +
                                      g0.kp.cwiseProduct(std::get<0>(refs).position - ctx.kin.tool_position);
    CHECK(max_abs_diff(xdd.head<3>(), x_star_pos) < 1e-8 * (1 + x_star_pos.norm()));
    const auto& g1 = std::get<1>(c.gains);
    const Vec<double, 3> e_ori = ToolOrientationTask::error(std::get<1>(refs).position,
                                                            ToolOrientationTask::value(ctx));
    const Vec<double, 3> x_star_ori = g1.kv.cwiseProduct(std::get<1>(refs).velocity - ctx.jacobian.bottomRows<3>() * meas.qd) +
                                      g1.kp.cwiseProduct(e_ori);
    CHECK(max_abs_diff(xdd.tail<3>(), x_star_ori) < 1e-8 * (1 + x_star_ori.norm()));
  }
}

// Forward kinematics against the chain of homogeneous transforms written out
// directly (Eigen::Isometry3d): T_i = T_{i-1} Trans(p_i) R_tree,i Joint_i(q_i).
// The Panda's joints all take the +z fast path, the mixed chain's the general one.
template <int N>
void check_forward_kinematics_against_transforms(const SpatialChain<double, N>& m, unsigned seed) {
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<double, N> q = random_vec<N>(rng, -3.0, 3.0);
    SpatialKinematics<double, N> k;
    forward_kinematics(m, q, k);
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    for (int i = 0; i < N; ++i) {
      t = t * Eigen::Translation3d(m.tree_translation[i]) * Eigen::Isometry3d(m.tree_rotation[i]);
      CHECK(max_abs_diff(k.joint_axis[i], t.linear() * m.axis[i]) < 1e-14);
      if (m.type[i] == JointType::revolute) {
        t = t * Eigen::AngleAxisd(q(i), m.axis[i]);
      } else {
        t = t * Eigen::Translation3d(q(i) * m.axis[i]);
      }
      CHECK(max_abs_diff(k.rotation[i], t.linear()) < 1e-14);
      CHECK(max_abs_diff(k.origin[i], t.translation()) < 1e-14);
    }
    t = t * Eigen::Translation3d(m.tool_translation) * Eigen::Isometry3d(m.tool_rotation);
    CHECK(max_abs_diff(k.tool_rotation, t.linear()) < 1e-14);
    CHECK(max_abs_diff(k.tool_position, t.translation()) < 1e-14);
  }
}

TEST(Spatial, ForwardKinematicsEqualsHomogeneousTransformChain) {
  const auto panda = models::panda<double>();
  for (int i = 0; i < 7; ++i) CHECK(panda.axis[std::size_t(i)] == Vec3<double>::UnitZ());  // the fast path is taken
  check_forward_kinematics_against_transforms(panda, 78);
  check_forward_kinematics_against_transforms(mixed_chain(), 79);
}

// A controller decides forward kinematics' per-joint paths once, when it is
// built (prepare_task_context); the result must be that of deciding them at
// every call, bit for bit, and a context planned for one model must not apply
// that plan to another.
template <int N>
void check_planned_context_matches_unplanned(const SpatialChain<double, N>& m, const SpatialChain<double, N>& other,
                                             unsigned seed) {
  std::mt19937 rng(seed);
  SpatialTaskContext<double, N> planned;
  prepare_task_context(m, planned);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<double, N> q = random_vec<N>(rng, -3.0, 3.0);
    const Vec<double, N> qd = random_vec<N>(rng, -1.5, 1.5);
    SpatialTaskContext<double, N> unplanned;
    update_task_context(m, q, qd, true, planned);
    update_task_context(m, q, qd, true, unplanned);
    CHECK(max_abs_diff(planned.jacobian, unplanned.jacobian) == 0.0);
    CHECK(max_abs_diff(planned.jdot_qdot, unplanned.jdot_qdot) == 0.0);
    CHECK(max_abs_diff(planned.kin.tool_rotation, unplanned.kin.tool_rotation) == 0.0);
    CHECK(max_abs_diff(planned.kin.tool_position, unplanned.kin.tool_position) == 0.0);
    SpatialTaskContext<double, N> other_unplanned;
    update_task_context(other, q, qd, true, planned);  // planned for m, not for other
    update_task_context(other, q, qd, true, other_unplanned);
    CHECK(max_abs_diff(planned.kin.tool_position, other_unplanned.kin.tool_position) == 0.0);
    CHECK(max_abs_diff(planned.jacobian, other_unplanned.jacobian) == 0.0);
  }
}

TEST(Spatial, PlannedForwardKinematicsEqualsPerCallDecisions) {
  // The mixed chain (prismatic joints, skewed axes) and a Panda whose every
  // other joint slides along a skewed axis: every path of forward_kinematics.
  auto changed = models::panda<double>();
  for (int i = 0; i < 7; i += 2) {
    changed.type[std::size_t(i)] = JointType::prismatic;
    changed.axis[std::size_t(i)] = Vec3<double>(0.2, -0.3, 1.0).normalized();
  }
  check_planned_context_matches_unplanned(models::panda<double>(), changed, 80);
  check_planned_context_matches_unplanned(changed, models::panda<double>(), 81);
  auto mixed_z = mixed_chain();
  mixed_z.axis[0] = Vec3<double>::UnitZ();
  check_planned_context_matches_unplanned(mixed_chain(), mixed_z, 82);
}

TEST(Spatial, OrientationErrorIsTheRotationBetweenFrames) {
  const Vec3<double> a(0.3, -0.2, 0.5), d(-0.1, 0.4, 0.2);
  const Vec3<double> e = ToolOrientationTask::error(d, a);
  // exp(e) R_a = R_d.
  CHECK(max_abs_diff(rotation_from_vector(e) * rotation_from_vector(a), rotation_from_vector(d)) < 1e-12);
  CHECK(max_abs_diff(ToolOrientationTask::error(a, a), Vec3<double>::Zero()) < 1e-12);
}

// The controllers take the orientation error from the context's rotation
// matrix (error_at, through task_errors); it must be the same rotation, and
// satisfy exp(e) R = R_d, at postures and references all over SO(3).
TEST(Spatial, OrientationErrorFromTheContextEqualsTheVectorForm) {
  std::mt19937 rng(77);
  const auto model = models::panda<double>();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    SpatialTaskContext<double, 7> c;
    const Vec<double, 7> q = osftde::test::random_vec<7>(rng, -2.5, 2.5);
    update_task_context(model, q, Vec<double, 7>::Zero().eval(), false, c);
    Vec3<double> d(u(rng), u(rng), u(rng));
    d *= 3.0 * std::abs(u(rng)) / d.norm();  // angles up to 3 rad
    const Vec3<double> from_context = ToolOrientationTask::error_at(d, c);
    const Vec3<double> from_vectors = ToolOrientationTask::error(d, ToolOrientationTask::value(c));
    CHECK(max_abs_diff(rotation_from_vector(from_context) * c.kin.tool_rotation, rotation_from_vector(d)) < 1e-12);
    if (from_context.norm() < 3.0)  // away from the +-pi ambiguity of the log
      CHECK(max_abs_diff(from_context, from_vectors) < 1e-9);
    // What the controllers call:
    TaskReference<double, 3> ref;
    ref.position = d;
    Vec<double, 3> e, xd, ed;
    task_errors<ToolOrientationTask>(c, c.jacobian.bottomRows<3>().eval(), ref, Vec<double, 7>::Zero().eval(), e, xd, ed);
    CHECK(max_abs_diff(e, from_context) == 0.0);
  }
}
