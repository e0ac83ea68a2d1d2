// Table I relations, on a shortened run (one swing period), as a regression
// test of the whole chain: offline A_bar, controllers, plant.
#include <algorithm>

#include "osftde/nominal_inertia_table.hpp"
#include "osftde/sim/paper_report.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using namespace osftde::sim;

namespace {
const PaperCaseResult& find(const std::vector<PaperCaseResult>& rows, PaperController c, PaperModelError e) {
  return *std::find_if(rows.begin(), rows.end(),
                       [&](const PaperCaseResult& r) { return r.controller == c && r.model_error == e; });
}
}  // namespace

TEST_GROUP(PaperScenario){};

TEST(PaperScenario, TableOneRelationsHoldOnAShortRun) {
  PaperScenarioOptions o;
  o.settle_time = 0.5;
  o.duration = 2.0;  // one swing period
  const PaperNominalInertias nominal{
      {table_matrix<double, 3>(generated::paper_arm.nominal_inertia_inverse)},
      {table_matrix<double, 3>(generated::paper_arm_alternating_5pct.nominal_inertia_inverse)}};
  const auto rows = run_paper_table1(o, nominal, false);
  using C = PaperController;
  using E = PaperModelError;
  for (const auto& r : rows) CHECK(!r.faulted);
  const auto& osf_exact = find(rows, C::osf, E::none);
  const auto& pinv = find(rows, C::pseudo_inverse, E::none);
  // The exact-model OSF keeps the end effector still; the pseudo-inverse does not.
  CHECK(osf_exact.max_ee_deviation_m < 1e-4);
  CHECK(pinv.max_ee_deviation_m > 10.0 * osf_exact.max_ee_deviation_m);
  // Under wrong parameters and an unmodelled payload OSFTDE beats OSF by 3x on both columns.
  for (E e : {E::params_5pct, E::payload_5pct}) {
    const auto& osf = find(rows, C::osf, e);
    const auto& tde = find(rows, C::osftde, e);
    CHECK(osf.max_ee_deviation_m > 3.0 * tde.max_ee_deviation_m);
    CHECK(osf.max_orientation_error_deg > 3.0 * tde.max_orientation_error_deg);
  }
  // OSFTDE does not read b or g, so a wrong b/g cannot change it.
  DOUBLES_EQUAL(find(rows, C::osftde, E::inertia_5pct).max_ee_deviation_m,
                find(rows, C::osftde, E::params_5pct).max_ee_deviation_m, 0.0);
}
