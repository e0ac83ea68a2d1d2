// The Gauss-principle paper's figure-eight scenario on the 7-DOF arm, shortened
// (one fast cycle, coarser plant integration) so that it runs in the debug
// build: the reference's derivatives, the exact-model laws meeting the task in
// closed loop (Theorem 3 through the plant), and the model-error ranking.
#include <cmath>

#include "osftde/sim/gauss_nominal_inertia.hpp"
#include "osftde/sim/gauss_scenario.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using namespace osftde::sim;

TEST_GROUP(GaussScenario){};

// x-dot and x-ddot of the figure eight against central differences of x, in
// the ramp and after it; the reference starts at rest at the centre and spans
// 2 h by w.
TEST(GaussScenario, FigureEightDerivativesAndSize) {
  FigureEight e;
  e.centre = Vec<double, 3>(0.3, 0.0, 0.5);
  e.height = 0.05;
  e.width = 0.1;
  e.omega = 2.0 * kPi / 4.0;
  e.settle = 0.5;
  e.ramp = 2.0;
  const double h = 1e-5;
  double zmin = 1e9, zmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (double t = 0.0; t < 12.0; t += 0.0371) {
    Vec<double, 3> x, xd, xdd, xp, xdp, xddp, xm, xdm, xddm;
    e.sample(t, x, xd, xdd);
    e.sample(t + h, xp, xdp, xddp);
    e.sample(t - h, xm, xdm, xddm);
    CHECK_TRUE(((xp - xm) / (2 * h) - xd).norm() < 1e-6);
    CHECK_TRUE(((xdp - xdm) / (2 * h) - xdd).norm() < 1e-5);
    zmin = std::min(zmin, x(2));
    zmax = std::max(zmax, x(2));
    ymin = std::min(ymin, x(1));
    ymax = std::max(ymax, x(1));
    DOUBLES_EQUAL(0.3, x(0), 0.0);  // planar: x constant
  }
  DOUBLES_EQUAL(0.10, zmax - zmin, 1e-3);
  DOUBLES_EQUAL(0.10, ymax - ymin, 1e-3);
  Vec<double, 3> x, xd, xdd;
  e.sample(0.0, x, xd, xdd);
  CHECK_TRUE((x - e.centre).norm() < 1e-15);
  CHECK_TRUE(xd.norm() < 1e-15 && xdd.norm() < 1e-15);
}

namespace {
GaussScenarioOptions gauss_short_options() {
  GaussScenarioOptions o;
  o.substeps = 2;
  o.settle_time = 0.2;
  o.ramp_time = 1.0;
  o.scored_cycles = 1;
  return o;
}
}  // namespace

// With the exact model every metric meets the task in closed loop up to the
// one-period command delay of the drives: micrometres on a 0.1 m figure.
TEST(GaussScenario, ExactModelTracksTheFigureEight) {
  const GaussScenarioOptions o = gauss_short_options();
  const GaussNominalInertia unused;
  for (GaussScenarioController c : {GaussScenarioController::gauss_m2, GaussScenarioController::gauss_m1}) {
    const GaussCaseResult r = run_gauss_case(c, GaussModelError::none, 4.0, o, unused, false);
    CHECK_FALSE(r.faulted || r.safe_stop);
    LONGS_EQUAL(0, r.saturated_steps);
    CHECK_TRUE(r.rms_error_m < 5e-5);
  }
}

// With link masses and inertias 10 % off (alternating), the model-based laws
// are off by millimetres, OSFTDE (time-delay estimation) by far less.
TEST(GaussScenario, TimeDelayEstimationBeatsTheWrongModel) {
  const GaussScenarioOptions o = gauss_short_options();
  const GaussNominalInertia nominal = gauss_nominal_inertia(GaussModelError::alternating_10pct);
  CHECK_TRUE(nominal.admissible);
  const GaussCaseResult m2 =
      run_gauss_case(GaussScenarioController::gauss_m2, GaussModelError::alternating_10pct, 4.0, o, nominal, false);
  const GaussCaseResult tde =
      run_gauss_case(GaussScenarioController::osftde, GaussModelError::alternating_10pct, 4.0, o, nominal, false);
  CHECK_FALSE(m2.faulted || tde.faulted || m2.safe_stop || tde.safe_stop);
  CHECK_TRUE(m2.rms_error_m > 1e-3);
  CHECK_TRUE(tde.rms_error_m < 0.1 * m2.rms_error_m);
  CHECK_TRUE(tde.max_tde_energy_norm < 1.0);  // the stability condition held along the path flown
}
