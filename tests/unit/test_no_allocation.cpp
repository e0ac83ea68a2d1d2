// The control path never allocates: every controller's step() runs under
// Eigen's runtime malloc guard (debug build, EIGEN_RUNTIME_NO_MALLOC) and
// under a counting allocator wrapped around malloc (every build).
#include <vector>

#include <Eigen/LU>

#include "alloc_counter.hpp"
#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/overactuated.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct_schedule.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;

namespace {
struct EigenMallocForbidden {
#ifdef EIGEN_RUNTIME_NO_MALLOC
  EigenMallocForbidden() { Eigen::internal::set_is_malloc_allowed(false); }
  ~EigenMallocForbidden() { Eigen::internal::set_is_malloc_allowed(true); }
#endif
};

template <typename Controller, int N>
std::size_t allocations_in_steps(Controller& ctrl, const JointMeasurement<double, N>& m,
                                 const typename Controller::References& refs) {
  test::CountAllocations count;
  EigenMallocForbidden guard;
  for (int i = 0; i < 100; ++i) {
    JointMeasurement<double, N> mi = m;
    mi.qd *= 1.0 + 0.001 * i;
    const auto out = ctrl.step(mi, refs);
    (void)out;
  }
  return count.count();
}

template <typename Gains>
void set_gains(Gains& g) {
  std::apply([&](auto&... level) { ((level.kp.setConstant(100.0), level.kv.setConstant(20.0)), ...); }, g);
}

// The 7-link chain with three tasks (end-effector position, orientation,
// full posture), its sample, and OSFTDE's Config at that sample.
using SevenJointOsftde =
    OsftdeController<PlanarChain<double, 7>, EndEffectorPositionTask, EndEffectorOrientationTask, JointPostureTask<7>>;
JointMeasurement<double, 7> seven_joint_sample() {
  JointMeasurement<double, 7> m;
  m.q.setConstant(0.3);
  m.qd.setConstant(0.1);
  return m;
}
SevenJointOsftde::Config seven_joint_config(const JointMeasurement<double, 7>& m) {
  const PlanarChain<double, 7> arm = uniform_rod_chain<double, 7>(0.2, 1.0);
  PlanarKinematics<double, 7> k;
  forward_kinematics(arm, m.q, k);
  SevenJointOsftde::Config tc{arm, mass_matrix(arm, k).inverse(), 1e-3, {}, Vec<double, 7>::Constant(100.0)};
  set_gains(tc.gains);
  return tc;
}
}  // namespace

TEST_GROUP(NoAllocation){};

TEST(NoAllocation, CounterSeesAnAllocation) {
  // Positive control: the counter does see heap use.
  test::CountAllocations count;
  std::vector<double> v(16, 1.0);
  CHECK(count.count() >= 1);
  CHECK(v[3] == 1.0);
}

TEST(NoAllocation, PaperArmControllersDoNotAllocate) {
  using Arm = PlanarChain<double, 3>;
  using Osftde = OsftdeController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
  using Osf = OsfController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
  using Pinv = PseudoInverseController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
  const Arm arm = paper_3dof_arm<double>();
  JointMeasurement<double, 3> m;
  m.q = Vec<double, 3>(0.5, 1.0, 0.5);
  m.qd = Vec<double, 3>(0.1, -0.2, 0.3);
  PlanarKinematics<double, 3> k;
  forward_kinematics(arm, m.q, k);
  const Mat<double, 3, 3> a_inv = mass_matrix(arm, k).inverse();

  Osftde::Config tc{arm, a_inv, 1e-3, {}, Vec<double, 3>::Constant(100.0)};
  set_gains(tc.gains);
  Osftde osftde(tc);
  Osf osf({arm, arm, tc.gains, tc.torque_limit});
  Pinv pinv({arm, tc.gains, tc.torque_limit});
  Osftde::References refs;
  std::get<0>(refs).position = Vec<double, 2>(0.1, 1.0);
  std::get<1>(refs).velocity(0) = 0.3;
  CHECK_EQUAL(0u, allocations_in_steps(osftde, m, refs));
  CHECK_EQUAL(0u, allocations_in_steps(osf, m, refs));
  CHECK_EQUAL(0u, allocations_in_steps(pinv, m, refs));
}

TEST(NoAllocation, SevenJointThreeTaskOsftdeDoesNotAllocate) {
  using Osftde = SevenJointOsftde;
  const JointMeasurement<double, 7> m = seven_joint_sample();
  Osftde::Config tc = seven_joint_config(m);
  Osftde osftde(tc);
  Osftde::References refs;
  CHECK_EQUAL(0u, allocations_in_steps(osftde, m, refs));
}

TEST(NoAllocation, OsftdeWithTheEstimateFilterAndTheCorrectionDoesNotAllocate) {
  // The options of osftde.hpp beyond the paper: the estimate's low-pass Q,
  // the correcting element (ideal velocity feedback and switching term), the
  // posture behaviour's filtered estimate, and intervals of k periods.
  using Osftde = SevenJointOsftde;
  const JointMeasurement<double, 7> m = seven_joint_sample();
  Osftde::Config tc = seven_joint_config(m);
  tc.estimate_filter_cutoff = 50.0;
  tc.correction.ideal_velocity_gain = 50.0;
  tc.correction.switching_gain = 0.5;
  tc.correction.boundary_layer = 1e-3;
  tc.posture.enabled = true;
  tc.posture.kp.setConstant(25.0);
  tc.posture.kv.setConstant(10.0);
  Osftde osftde(tc);
  Osftde::References refs;
  std::get<0>(refs).position = Vec<double, 2>(0.5, 0.8);
  CHECK_EQUAL(0u, allocations_in_steps(osftde, m, refs));
  test::CountAllocations count;
  {
    EigenMallocForbidden guard;
    const auto out = osftde.step(m, refs, StepInterval<double, 7>{3, osftde.computed_torque()});
    CHECK(!is_fault(out.status));
  }
  CHECK_EQUAL(0u, count.count());
}

TEST(NoAllocation, OsftdeWithAScheduledNominalInertiaDoesNotAllocate) {
  // The configuration-scheduled A_bar, switching cells at every step (q2
  // alternating across a cell boundary beyond the hysteresis): the lookup,
  // the copy of the cell's pair and the recomputed estimate.
  using Arm = PlanarChain<double, 3>;
  using Osftde = OsftdeController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
  const NominalInertiaSchedule<3>& s = generated::paper_arm_alternating_5pct_schedule;
  Osftde::Config tc{paper_3dof_arm<double>(), Mat<double, 3, 3>::Zero(), 1e-3, {}, Vec<double, 3>::Constant(100.0)};
  set_gains(tc.gains);
  tc.schedule = &s;
  Osftde osftde(tc);
  CHECK(osftde.nominal_inertia_valid());
  Osftde::References refs;
  std::get<0>(refs).position = Vec<double, 2>(0.1, 1.0);
  const double boundary = s.lower[0] + 2 * s.cell_width[0];  // between the q2 cells 1 and 2
  test::CountAllocations count;
  {
    EigenMallocForbidden guard;
    for (int i = 0; i < 100; ++i) {
      JointMeasurement<double, 3> m;
      m.q = Vec<double, 3>(0.5, boundary + (i % 2 ? 2.0 : -2.0) * s.hysteresis, 0.5);
      m.qd = Vec<double, 3>(0.1, -0.2, 0.3);
      const auto out = osftde.step(m, refs);
      (void)out;
    }
  }
  CHECK_EQUAL(0u, count.count());
  LONGS_EQUAL(99, osftde.schedule_switches());
}

// The contact controllers (issue 14): the steps that take the wrench, and the
// overactuated law, under the same two checks.
TEST(NoAllocation, ContactControllersDoNotAllocate) {
  using Panda = SpatialChain<double, 7>;
  using Gauss = GaussController<Panda, ToolPositionTask>;
  using Osftde = OsftdeController<Panda, ToolPositionTask>;
  JointMeasurement<double, 7> m;
  m.q << 0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.7;
  m.qd.setConstant(0.1);
  WrenchMeasurement<double> w;
  w.force = Vec<double, 3>(1.0, -2.0, -10.0);
  w.moment = Vec<double, 3>(0.1, 0.0, -0.2);
  w.valid = true;
  Gauss::References refs;
  std::get<0>(refs).position = Vec<double, 3>(0.4, 0.0, 0.4);

  Gauss::Config gc;
  gc.model = models::panda<double>();
  set_gains(gc.gains);
  gc.torque_limit.setConstant(1e3);
  std::get<0>(gc.interaction).mode = TaskMode::impedance;
  std::get<0>(gc.interaction).impedance.damping = Mat<double, 3, 3>::Identity() * 20.0;
  std::get<0>(gc.interaction).impedance.stiffness = Mat<double, 3, 3>::Identity() * 100.0;
  Gauss impedance(gc);
  std::get<0>(gc.interaction).mode = TaskMode::hybrid;
  std::get<0>(gc.interaction).constraint_normal = Vec<double, 3>(0, 0, -1);
  std::get<0>(gc.interaction).normal_force = 10.0;
  Gauss hybrid(gc);

  Osftde::Config oc;
  oc.kinematics = models::panda<double>();
  oc.nominal_inertia_inverse = Mat<double, 7, 7>::Identity() * 2.0;
  set_gains(oc.gains);
  oc.torque_limit.setConstant(1e3);
  std::get<0>(oc.interaction) = std::get<0>(gc.interaction);
  std::get<0>(oc.interaction).mode = TaskMode::implicit_force;
  Osftde implicit_force(oc);

  using Over = OveractuatedController<PlanarChain<double, 2>, 4>;
  Over::Config vc;
  vc.model = uniform_rod_chain<double, 2>(0.5, 1.0);
  vc.actuation << -0.04, 0.04, 0, 0, 0, 0, -0.04, 0.04;
  vc.gains.kp.setConstant(100.0);
  vc.gains.kv.setConstant(20.0);
  vc.actuator_limit.setConstant(1e3);
  Over over(vc);
  JointMeasurement<double, 2> m2;
  m2.q = Vec<double, 2>(0.3, 0.6);
  TaskReference<double, 2> r2;
  r2.position = Vec<double, 2>(0.5, 0.5);

  test::CountAllocations count;
  {
    EigenMallocForbidden guard;
    for (int i = 0; i < 100; ++i) {
      JointMeasurement<double, 7> mi = m;
      mi.qd *= 1.0 + 0.001 * i;
      (void)impedance.step(mi, refs, w);
      (void)hybrid.step(mi, refs, w);
      (void)implicit_force.step(mi, refs, StepInterval<double, 7>{}, w);
      (void)over.step(m2, r2);
    }
  }
  CHECK_EQUAL(0u, count.count());
  CHECK_FALSE(impedance.faulted() || hybrid.faulted() || implicit_force.faulted() || over.faulted());
}
