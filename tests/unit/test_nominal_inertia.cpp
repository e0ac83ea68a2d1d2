// The offline nominal-inertia check, against closed forms, and the table the
// build generated for the firmware.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "osftde/sim/nominal_inertia_design.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct_schedule.hpp"
#include "osftde_generated/nominal_inertia_panda.hpp"
#include "osftde_generated/nominal_inertia_panda_alternating_10pct.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_spd;

TEST_GROUP(NominalInertia){};

TEST(NominalInertia, DiagonalCaseMatchesClosedForm) {
  // A = diag(a), A_bar = diag(b): I - A^-1 A_bar = diag(1 - b/a) in both norms.
  const Vec<double, 3> a(2.0, 0.5, 0.1), b(1.0, 0.9, 0.25);
  const double expected = (Vec<double, 3>::Ones() - b.cwiseQuotient(a)).cwiseAbs().maxCoeff();
  const Mat<double, 3, 3> am = a.asDiagonal(), bm = b.asDiagonal();
  DOUBLES_EQUAL(expected, (tde_stability_norm<double, 3>(am, bm, TdeNorm::norm2)), 1e-12);
  DOUBLES_EQUAL(expected, (tde_stability_norm<double, 3>(am, bm, TdeNorm::energy)), 1e-12);
}

TEST(NominalInertia, EnergyNormIsSpectralRadiusAndBelowTwoNorm) {
  std::mt19937 rng(61);
  for (int t = 0; t < 20; ++t) {
    const Mat<double, 3, 3> a = random_spd<3>(rng, 0.2), b = random_spd<3>(rng, 0.2);
    const Mat<double, 3, 3> e = Mat<double, 3, 3>::Identity() - a.inverse() * b;
    const double rho = e.eigenvalues().cwiseAbs().maxCoeff();
    DOUBLES_EQUAL(rho, (tde_stability_norm<double, 3>(a, b, TdeNorm::energy)), 1e-9);
    CHECK((tde_stability_norm<double, 3>(a, b, TdeNorm::norm2)) >= rho - 1e-12);
  }
}

TEST(NominalInertia, SinglePostureGridGivesExactInertiaAndRangeZeroToTwo) {
  // One posture, shape A(q): I - s I, so s = 1 is optimal (norm 0) and the
  // admissible scales are 0 < s < 2.
  std::mt19937 rng(62);
  const Mat<double, 3, 3> a = random_spd<3>(rng, 0.3);
  auto inertia_at = [&](const Vec<double, 3>&) { return a; };
  const PostureGrid<double, 3> grid{Vec<double, 3>::Zero(), Vec<double, 3>::Zero(), 1};
  const auto r = choose_nominal_inertia<double, 3>(inertia_at, grid, a, TdeNorm::energy);
  DOUBLES_EQUAL(1.0, r.scale, 1e-6);
  DOUBLES_EQUAL(0.0, r.worst_norm, 1e-6);
  CHECK(r.admissible);
  DOUBLES_EQUAL(0.0, r.admissible_min, 1e-6);
  DOUBLES_EQUAL(2.0, r.admissible_max, 1e-6);
  CHECK(max_abs_diff(r.nominal_inertia * r.nominal_inertia_inverse, Mat<double, 3, 3>::Identity()) < 1e-10);
}

TEST(NominalInertia, ScaledIdentityBoundMatchesSmallestEigenvalue) {
  // A_bar = c I is admissible in the energy norm iff c < 2 lambda_min(A) over the grid.
  const auto arm = paper_3dof_arm<double>();
  auto inertia_at = [&](const Vec<double, 3>& q) {
    PlanarKinematics<double, 3> k;
    forward_kinematics(arm, q, k);
    return mass_matrix(arm, k);
  };
  const PostureGrid<double, 3> grid{Vec<double, 3>(0.3, 0.8, 0.3), Vec<double, 3>(0.7, 1.2, 0.7), 4};
  double lambda_min = 1e9;
  for (long i = 0; i < grid.size(); ++i)
    lambda_min = std::min(lambda_min, inertia_at(grid.at(i)).eigenvalues().real().minCoeff());
  const auto r = choose_nominal_inertia<double, 3>(inertia_at, grid, Mat<double, 3, 3>::Identity(), TdeNorm::energy);
  DOUBLES_EQUAL(2.0 * lambda_min, r.admissible_max, 1e-6);
}

TEST(NominalInertia, GeneratedTablesAreConsistent) {
  for (const auto* t : {&generated::paper_arm, &generated::paper_arm_alternating_5pct}) {
    const Mat<double, 3, 3> a_bar = table_matrix<double, 3>(t->nominal_inertia);
    const Mat<double, 3, 3> a_bar_inv = table_matrix<double, 3>(t->nominal_inertia_inverse);
    CHECK(max_abs_diff(a_bar * a_bar_inv, Mat<double, 3, 3>::Identity()) < 1e-10);
    CHECK(t->scale > t->admissible_min && t->scale < t->admissible_max);
    CHECK(t->worst_energy_norm < 1.0);
    // A_bar is the scaled model inertia at the grid centre.
    const Vec<double, 3> q(t->center[0], t->center[1], t->center[2]);
    auto model = paper_3dof_arm<double>();
    if (std::string(t->model) == "paper_arm_alternating_5pct") model = scale_link_inertia(model, {0.05, -0.05, 0.05});
    PlanarKinematics<double, 3> k;
    forward_kinematics(model, q, k);
    CHECK(max_abs_diff(a_bar, t->scale * mass_matrix(model, k)) < 1e-10);
  }
}

// The Panda's tables (cmake/panda_nominal_inertia.cmake): A_bar = s A(q_ready)
// of the model each was chosen for, its inverse, and the energy norm at the
// grid's corners (recomputed here, as the spectral radius of I - A^-1 A_bar)
// within the header's worst case.
TEST(NominalInertia, GeneratedPandaTablesAreConsistent) {
  for (const auto* t : {&generated::panda, &generated::panda_alternating_10pct}) {
    const Mat<double, 7, 7> a_bar = table_matrix<double, 7>(t->nominal_inertia);
    const Mat<double, 7, 7> a_bar_inv = table_matrix<double, 7>(t->nominal_inertia_inverse);
    CHECK(max_abs_diff(a_bar * a_bar_inv, Mat<double, 7, 7>::Identity()) < 1e-10);
    CHECK(t->worst_energy_norm < 1.0);
    SpatialChain<double, 7> model = models::panda<double>();
    if (std::string(t->model) == "panda_alternating_10pct")
      for (int i = 0; i < 7; ++i) {  // x1.1, x0.9, ... (the Gauss scenario's alternating_10pct)
        model.mass[i] *= i % 2 ? 0.9 : 1.1;
        model.inertia[i] *= i % 2 ? 0.9 : 1.1;
      }
    Vec<double, 7> q0;
    for (int i = 0; i < 7; ++i) q0(i) = t->center[i];
    SpatialKinematics<double, 7> k;
    forward_kinematics(model, q0, k);
    CHECK(max_abs_diff(a_bar, t->scale * mass_matrix(model, k)) < 1e-10);
    const double hw = t->grid_half_width_deg * kPi / 180.0;
    for (int corner = 0; corner < 128; ++corner) {
      Vec<double, 7> q = q0;
      for (int i = 0; i < 7; ++i) q(i) += (corner >> i & 1) ? hw : -hw;
      forward_kinematics(model, q, k);
      const Mat<double, 7, 7> e = Mat<double, 7, 7>::Identity() - mass_matrix(model, k).inverse() * a_bar;
      CHECK(e.eigenvalues().cwiseAbs().maxCoeff() <= t->worst_energy_norm + 1e-9);
    }
  }
}

// The scheduled A_bar's table (cmake/paper_nominal_inertia.cmake): the cell
// lookup against a scan of the cells' boxes, the hysteresis against its
// definition, every cell's pair against the model, and the stability
// condition over every cell widened by the hysteresis at random postures (not
// the tool's grid), below the table's bound 0.5.
TEST(NominalInertia, ScheduleLookupMatchesADirectEvaluation) {
  const NominalInertiaSchedule<3>& s = generated::paper_arm_alternating_5pct_schedule;
  CHECK_EQUAL(2, s.dims);
  CHECK_EQUAL(s.cells[0] * s.cells[1], s.cell_count);
  std::mt19937 rng(63);
  std::uniform_real_distribution<double> angle(-2.0, 2.5);
  for (int t = 0; t < 20000; ++t) {
    const Vec<double, 3> q(angle(rng), angle(rng), angle(rng));
    int expected = 0, stride = 1;
    bool holds_expected[64];
    for (int c = 0; c < s.cell_count; ++c) holds_expected[c] = true;
    for (int d = 0; d < s.dims; ++d) {
      const double x = q(s.joint[d]);
      int i = 0;  // the last cell whose lower edge is at or below x (the first below the grid)
      for (int k = 1; k < s.cells[d]; ++k)
        if (x >= s.lower[d] + k * s.cell_width[d]) i = k;
      expected += i * stride;
      for (int c = 0; c < s.cell_count; ++c) {
        const int ic = (c / stride) % s.cells[d];
        const double lo = s.lower[d] + ic * s.cell_width[d] - s.hysteresis;
        const double hi = lo + s.cell_width[d] + 2 * s.hysteresis;
        if ((ic > 0 && x < lo) || (ic + 1 < s.cells[d] && x > hi)) holds_expected[c] = false;
      }
      stride *= s.cells[d];
    }
    CHECK_EQUAL(expected, (schedule_cell<double, 3>(s, q)));
    for (int c = 0; c < s.cell_count; ++c) CHECK_EQUAL(holds_expected[c], (schedule_cell_holds<double, 3>(s, c, q)));
  }
}

TEST(NominalInertia, ScheduleCellsMeetTheStabilityConditionOverTheirCells) {
  const NominalInertiaSchedule<3>& s = generated::paper_arm_alternating_5pct_schedule;
  const auto model = scale_link_inertia(paper_3dof_arm<double>(), {0.05, -0.05, 0.05});
  auto inertia_at = [&](const Vec<double, 3>& q) {
    PlanarKinematics<double, 3> k;
    forward_kinematics(model, q, k);
    return mass_matrix(model, k);
  };
  std::mt19937 rng(64);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  for (int c = 0; c < s.cell_count; ++c) {
    const Mat<double, 3, 3> a_bar = schedule_matrix<double, 3>(s.nominal_inertia, c);
    const Mat<double, 3, 3> a_bar_inv = schedule_matrix<double, 3>(s.nominal_inertia_inverse, c);
    CHECK(max_abs_diff(a_bar * a_bar_inv, Mat<double, 3, 3>::Identity()) < 1e-10);
    const Vec<double, 3> qc = schedule_cell_centre<3>(s, c, Vec<double, 3>(0.3, 0.0, 0.0));
    CHECK(max_abs_diff(a_bar, s.scale[c] * inertia_at(qc)) < 1e-12);
    for (int t = 0; t < 60; ++t) {
      Vec<double, 3> q = qc;
      q(0) = 6.0 * u(rng) - 3.0;  // A(q) does not depend on joint 1
      for (int d = 0; d < s.dims; ++d)
        q(s.joint[d]) += (u(rng) - 0.5) * (s.cell_width[d] + 2 * s.hysteresis);
      const Mat<double, 3, 3> e = Mat<double, 3, 3>::Identity() - inertia_at(q).inverse() * a_bar;
      const double rho = e.eigenvalues().cwiseAbs().maxCoeff();
      worst = std::max(worst, rho);
      CHECK(rho < 0.5);
    }
  }
  std::printf("\n  scheduled A_bar: worst energy norm over %d cells at random postures %.4f (table: %.4f)", s.cell_count,
              worst, s.worst_energy_norm);
}

// The controller follows the table with hysteresis, takes each cell's pair
// as the table has it (no inversion), and refuses a table with a cell that is
// not an inertia.
TEST(NominalInertia, ControllerSelectsTheCellWithHysteresisAndRefusesABadTable) {
  using Osftde = OsftdeController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
  const NominalInertiaSchedule<3>& s = generated::paper_arm_alternating_5pct_schedule;
  Osftde::Config c{paper_3dof_arm<double>(), Mat<double, 3, 3>::Zero(), 1e-3, {}, Vec<double, 3>::Constant(100.0)};
  c.schedule = &s;
  Osftde ctrl(c);
  CHECK(ctrl.nominal_inertia_valid());
  Osftde::References refs;
  const double edge = s.lower[0] + 2 * s.cell_width[0], h = s.hysteresis;  // q2 between its cells 1 and 2
  const double q3 = s.lower[1] + 2.5 * s.cell_width[1];                      // inside q3's cell 2
  const int below = 1 + 2 * s.cells[0], above = 2 + 2 * s.cells[0];
  struct Step { double q2; int cell; };
  const Step path[] = {{edge - 2 * h, below}, {edge + 0.5 * h, below}, {edge + 1.5 * h, above},
                       {edge - 0.5 * h, above}, {edge - 1.5 * h, below}};
  for (const Step& p : path) {
    JointMeasurement<double, 3> m;
    m.q = Vec<double, 3>(0.3, p.q2, q3);
    m.qd.setZero();
    const auto out = ctrl.step(m, refs);
    CHECK_FALSE(is_fault(out.status));
    CHECK_EQUAL(p.cell, ctrl.schedule_cell());
    CHECK(ctrl.nominal_inertia_inverse() == (schedule_matrix<double, 3>(s.nominal_inertia_inverse, p.cell)));
    CHECK(ctrl.nominal_inertia() == (schedule_matrix<double, 3>(s.nominal_inertia, p.cell)));
  }
  LONGS_EQUAL(2, ctrl.schedule_switches());

  // One cell's inverse replaced by -I: not an inertia, every step a fault.
  double bad_inverse[64 * 9];
  for (int i = 0; i < s.cell_count * 9; ++i) bad_inverse[i] = s.nominal_inertia_inverse[i];
  for (int i = 0; i < 9; ++i) bad_inverse[7 * 9 + i] = i % 4 == 0 ? -1.0 : 0.0;
  NominalInertiaSchedule<3> bad = s;
  bad.nominal_inertia_inverse = bad_inverse;
  c.schedule = &bad;
  Osftde refused(c);
  CHECK_FALSE(refused.nominal_inertia_valid());
  JointMeasurement<double, 3> m;
  m.q = Vec<double, 3>(0.3, 1.0, 0.5);
  m.qd.setZero();
  CHECK(refused.step(m, refs).status == StepStatus::fault_invalid_model);
}
