// The offline nominal-inertia check, against closed forms, and the table the
// build generated for the firmware.
#include <cmath>

#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "osftde/sim/nominal_inertia_design.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct.hpp"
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
