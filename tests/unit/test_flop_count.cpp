// The exact FLOP count of one control step() of OSFTDE and of the OSF, on the
// counting scalar of sim/ (osftde/sim/counting_scalar.hpp), for a few sizes:
// planar chains of 3 and 7 links with k = 2 tasks (end-effector position +
// orientation, Fig. 4's setting) and the Panda's target configuration
// (position + orientation + null-space posture behaviour). The counts are
// asserted against the figures stated below, so that a change of the control
// path's arithmetic shows up in the test command, and against Table II of the
// OSFTDE paper.
//
// The inputs are bench_cycle's (targets/bench_cycle/cases.hpp): its chain,
// posture q0, A_bar = s A(q0), gains, references at q0 and the first entries
// of its measurement table. The count of a step does not depend on the
// measurement (checked on two steps) as long as no task loses rank.
#include <cmath>
#include <array>
#include <cstdint>
#include <cstdio>
#include <type_traits>
#include <tuple>

#include <Eigen/Cholesky>

#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/sim/counting_scalar.hpp"
#include "osftde_generated/nominal_inertia_panda.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct_schedule.hpp"
#include "panda_instances.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::sim::Counted;

namespace {

// FLOPs (+ - * /) of one step() with time-delay history (from the second step
// on), as bench_cycle counts them: the mean over its 1024-step table of the
// rows osftde:3:2, osf:3:2, osftde:7:2, osf:7:2, osftde:panda:2b and
// osf:panda:2b (`flops` in bench_cycle.json; flops_min = flops_max for these
// rows), measured at bench-lean's rewrite of bench_cycle, the same as before it.
constexpr std::uint64_t kOsftdePlanar3 = 383;
constexpr std::uint64_t kOsfPlanar3 = 642;
constexpr std::uint64_t kOsftdePlanar7 = 951;
constexpr std::uint64_t kOsfPlanar7 = 1990;
constexpr std::uint64_t kOsftdePandaTarget = 3329;
constexpr std::uint64_t kOsfPandaTarget = 8577;

template <int N_>
struct Planar {
  static constexpr int N = N_;
  static constexpr double scale = 1.0;  // A_bar = A(q0)
  static Mat<double, N, N> nominal_inertia_inverse(const Mat<double, N, N>& a_q0) {
    return (scale * a_q0).llt().solve(Mat<double, N, N>::Identity());
  }
  static constexpr bool posture = false;
  using Position = EndEffectorPositionTask;
  using Orientation = EndEffectorOrientationTask;
  template <typename S>
  static PlanarChain<S, N> model() { return uniform_rod_chain<S, N>(S(1.5 / N), S(1.0)); }
  static Vec<double, N> q0() {  // 30 deg, then 120/N deg per joint
    Vec<double, N> q = Vec<double, N>::Constant((120.0 / N) * kPi / 180);
    q(0) = kPi / 6;
    return q;
  }
};

struct PandaTarget {
  static constexpr int N = 7;
  // A_bar = s A(q_ready), the generated header's (cmake/panda_nominal_inertia.cmake)
  static Mat<double, N, N> nominal_inertia_inverse(const Mat<double, N, N>&) {
    return table_matrix<double, N>(generated::panda.nominal_inertia_inverse);
  }
  static constexpr bool posture = true;  // + the null-space posture behaviour
  using Position = ToolPositionTask;
  using Orientation = ToolOrientationTask;
  template <typename S>
  static SpatialChain<S, N> model() { return models::panda<S>(); }
  static Vec<double, N> q0() {
    Vec<double, N> q;
    q << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
    return q;
  }
};

// FLOPs of the steps 0, 1, 2 of a fresh controller on bench_cycle's inputs
// (step 0 has no time-delay history).
template <template <typename, typename...> class Controller, typename Robot>
std::array<std::uint64_t, 3> step_flops() {
  constexpr int Dof = Robot::N;
  using Model = decltype(Robot::template model<Counted>());
  using C = Controller<Model, typename Robot::Position, typename Robot::Orientation>;
  const auto model_d = Robot::template model<double>();
  const Vec<double, Dof> q0 = Robot::q0();
  typename model_traits<std::decay_t<decltype(model_d)>>::Context context0{};
  update_task_context(model_d, q0, Vec<double, Dof>::Zero().eval(), false, context0);

  typename C::Config config{};
  const Model model = Robot::template model<Counted>();
  if constexpr (std::is_same_v<C, OsftdeController<Model, typename Robot::Position, typename Robot::Orientation>>) {
    config.kinematics = model;
    config.nominal_inertia_inverse =
        Robot::nominal_inertia_inverse(mass_matrix(model_d, context0.kin)).template cast<Counted>();
    config.period = Counted(1e-3);
  } else {
    config.inertia_model = model;
    config.nonlinear_model = model;
  }
  std::apply([](auto&... g) { ((g.kp.setConstant(Counted(100.0)), g.kv.setConstant(Counted(20.0))), ...); },
             config.gains);
  config.torque_limit.setConstant(Counted(1e9));
  if constexpr (Robot::posture) {
    config.posture.enabled = true;
    config.posture.rest = q0.template cast<Counted>();
    config.posture.kp.setConstant(Counted(25.0));
    config.posture.kv.setConstant(Counted(10.0));
  }
  C controller(config);
  typename C::References refs;  // the task values at q0, at rest
  std::get<0>(refs).position = Robot::Position::value(context0).template cast<Counted>();
  std::get<1>(refs).position = Robot::Orientation::value(context0).template cast<Counted>();

  std::array<std::uint64_t, 3> flops{};
  const double w = 2 * kPi / 1.024;  // bench_cycle's table: one period over 1024 steps of 1 ms
  for (int s = 0; s < 3; ++s) {
    JointMeasurement<Counted, Dof> m;
    for (int j = 0; j < Dof; ++j) {
      m.q(j) = Counted(q0(j) + 0.1 * std::sin(w * s * 1e-3 + 0.7 * j));
      m.qd(j) = Counted(0.1 * w * std::cos(w * s * 1e-3 + 0.7 * j));
    }
    StepOutput<Counted, Dof> out;
    flops[std::size_t(s)] = osftde::sim::counted_ops([&] { out = controller.step(m, refs); }).flops();
    CHECK(out.status == StepStatus::ok);
  }
  return flops;
}

// Table II with m = the mean task size: (2 + 1) / 2 on the planar chains, 3 on the Panda.
double table2_osftde(int n, double m) { return osftde::sim::table2_osftde_flops(n, 2, m); }
double table2_osf(int n, double m) { return osftde::sim::table2_osf_flops(n, 2, m); }

}  // namespace

TEST_GROUP(FlopCount){};

TEST(FlopCount, Table2FormulasGiveThePapersFigures) {
  // Evaluated by hand from Table II (n, k = 2, m): OSFTDE / OSF.
  DOUBLES_EQUAL(246.75, table2_osftde(3, 1.5), 1e-9);
  DOUBLES_EQUAL(352.65, table2_osf(3, 1.5), 1e-9);
  DOUBLES_EQUAL(1016.75, table2_osftde(7, 1.5), 1e-9);
  DOUBLES_EQUAL(1527.85, table2_osf(7, 1.5), 1e-9);
  DOUBLES_EQUAL(2339.0, table2_osftde(7, 3.0), 1e-9);
  DOUBLES_EQUAL(3009.1, table2_osf(7, 3.0), 1e-9);
}

// The stated counts, and the same count on two different measurements.
TEST(FlopCount, PlanarChain3) {
  const auto tde = step_flops<OsftdeController, Planar<3>>();
  const auto osf = step_flops<OsfController, Planar<3>>();
  LONGS_EQUAL(kOsftdePlanar3, tde[1]);
  LONGS_EQUAL(tde[1], tde[2]);
  CHECK(tde[0] < tde[1]);  // without history: no time-delay estimate yet
  LONGS_EQUAL(kOsfPlanar3, osf[1]);
  LONGS_EQUAL(osf[1], osf[2]);
}

TEST(FlopCount, PlanarChain7) {
  const auto tde = step_flops<OsftdeController, Planar<7>>();
  const auto osf = step_flops<OsfController, Planar<7>>();
  LONGS_EQUAL(kOsftdePlanar7, tde[1]);
  LONGS_EQUAL(tde[1], tde[2]);
  LONGS_EQUAL(kOsfPlanar7, osf[1]);
  LONGS_EQUAL(osf[1], osf[2]);
}

TEST(FlopCount, PandaTargetConfiguration) {
  const auto tde = step_flops<OsftdeController, PandaTarget>();
  const auto osf = step_flops<OsfController, PandaTarget>();
  LONGS_EQUAL(kOsftdePandaTarget, tde[1]);
  LONGS_EQUAL(tde[1], tde[2]);
  LONGS_EQUAL(kOsfPandaTarget, osf[1]);
  LONGS_EQUAL(osf[1], osf[2]);
}

// Against Table II (k = 2, m = the mean task size; it has no term for the
// Panda's null-space posture, which the count includes): the counted OSFTDE
// step lies within a factor 2 of the formula either way; the counted OSF step
// lies above its formula, by at most 3x, because the formulas leave out the
// model evaluation (A(q), b, g, J-dot q-dot), which only the OSF does; so the
// counted OSF/OSFTDE ratio is at least Table II's, and Table II's is above 1.
TEST(FlopCount, CountsAgainstTable2) {
  struct Row {
    const char* what;
    double tde, osf, table2_tde, table2_osf;
  };
  const Row rows[] = {
      {"planar n = 3", double(kOsftdePlanar3), double(kOsfPlanar3), table2_osftde(3, 1.5), table2_osf(3, 1.5)},
      {"planar n = 7", double(kOsftdePlanar7), double(kOsfPlanar7), table2_osftde(7, 1.5), table2_osf(7, 1.5)},
      {"Panda target", double(kOsftdePandaTarget), double(kOsfPandaTarget), table2_osftde(7, 3.0), table2_osf(7, 3.0)},
  };
  for (const Row& r : rows) {
    CHECK_TRUE_TEXT(r.tde >= 0.5 * r.table2_tde && r.tde <= 2.0 * r.table2_tde, r.what);
    CHECK_TRUE_TEXT(r.osf >= r.table2_osf && r.osf <= 3.0 * r.table2_osf, r.what);
    CHECK_TRUE_TEXT(r.table2_osf > r.table2_tde, r.what);
    CHECK_TRUE_TEXT(r.osf / r.tde >= r.table2_osf / r.table2_tde, r.what);
  }
}

// The configuration-scheduled A_bar on the paper's arm (its generated table):
// a step inside the cell of the last one costs the constant A_bar's FLOPs on
// the controller's scalar (the lookup compares the posture with the cell's
// box in double: no arithmetic on S), a step that switches cells adds the
// recomputed estimate (A_bar'^-1 Gamma(t-L) and each level's projection).
TEST(FlopCount, ScheduledNominalInertiaAddsFlopsOnlyAtASwitch) {
  using Arm = PlanarChain<Counted, 3>;
  using C = OsftdeController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
  const NominalInertiaSchedule<3>& s = generated::paper_arm_alternating_5pct_schedule;
  const double edge = s.lower[0] + 2 * s.cell_width[0];  // q2 between its cells 1 and 2
  const Vec<double, 3> qa(0.5, edge - 0.1, 0.5), qb(0.5, edge + 0.1, 0.5);
  C::Config config{};
  config.kinematics = paper_3dof_arm<Counted>();
  config.period = Counted(1e-3);
  std::apply([](auto&... g) { ((g.kp.setConstant(Counted(100.0)), g.kv.setConstant(Counted(20.0))), ...); },
             config.gains);
  config.torque_limit.setConstant(Counted(1e9));
  config.nominal_inertia_inverse =
      schedule_matrix<Counted, 3>(s.nominal_inertia_inverse, schedule_cell<double, 3>(s, qa));
  C constant(config);
  config.schedule = &s;
  C scheduled(config);
  C::References refs;
  std::array<std::uint64_t, 4> f_constant{}, f_scheduled{};
  const Vec<double, 3> path[4] = {qa, qa + Vec<double, 3>::Constant(1e-3), qb, qb + Vec<double, 3>::Constant(1e-3)};
  for (int k = 0; k < 4; ++k) {
    JointMeasurement<Counted, 3> m;
    m.q = path[k].cast<Counted>();
    m.qd = Vec<Counted, 3>::Constant(Counted(0.1 * k));
    f_constant[std::size_t(k)] = osftde::sim::counted_ops([&] { (void)constant.step(m, refs); }).flops();
    f_scheduled[std::size_t(k)] = osftde::sim::counted_ops([&] { (void)scheduled.step(m, refs); }).flops();
  }
  std::printf("\n  paper arm OSFTDE FLOPs per step, constant / scheduled: %llu / %llu (no history), %llu / %llu, "
              "%llu / %llu (switch), %llu / %llu",
              (unsigned long long)f_constant[0], (unsigned long long)f_scheduled[0],
              (unsigned long long)f_constant[1], (unsigned long long)f_scheduled[1],
              (unsigned long long)f_constant[2], (unsigned long long)f_scheduled[2],
              (unsigned long long)f_constant[3], (unsigned long long)f_scheduled[3]);
  LONGS_EQUAL(1, scheduled.schedule_switches());
  for (int k : {0, 1, 3}) LONGS_EQUAL(f_constant[std::size_t(k)], f_scheduled[std::size_t(k)]);
  LONGS_EQUAL(f_constant[2] + 92, f_scheduled[2]);  // 383 + 92: A_bar'^-1 Gamma(t-L) and the two levels' recompute
}
