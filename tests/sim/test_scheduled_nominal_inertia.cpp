// The configuration-scheduled A_bar (beyond the paper) in closed loop on the
// paper's arm (params_5pct, the amplitude sweep's case): a swing that the
// constant A_bar loses and the schedule keeps, and the torque at the cell
// switches, with the estimate recomputed (the default) against the estimate
// kept across the switch (the inconsistency the recompute removes).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "osftde/nominal_inertia_table.hpp"
#include "osftde/sim/paper_report.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct_schedule.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using namespace osftde::sim;

namespace {
const NominalInertiaSchedule<3>& kSchedule = generated::paper_arm_alternating_5pct_schedule;

PaperScenarioOptions swing(double amplitude_deg) {
  PaperScenarioOptions o;
  o.settle_time = 0.5;
  o.duration = 2.0;  // one swing period: out to the amplitude and back
  o.swing_amplitude_deg = amplitude_deg;
  return o;
}

NominalInertia constant_nominal() {
  return {table_matrix<double, 3>(generated::paper_arm_alternating_5pct.nominal_inertia_inverse)};
}
NominalInertia scheduled_nominal() {
  NominalInertia n = constant_nominal();
  n.schedule = &kSchedule;
  return n;
}

// Largest cycle-to-cycle torque change (inf-norm over the joints), at the
// cycles where the schedule switched cell and at all others, during the swing;
// the cells followed on the measured q with the controller's rule.
struct TorqueSteps {
  double at_switch = 0.0, elsewhere = 0.0;
  int switches = 0;
};
TorqueSteps torque_steps(const PaperCaseResult& r, double from_t) {
  TorqueSteps s;
  int cell = -1;
  for (std::size_t k = 0; k < r.rows.size(); ++k) {
    const auto& row = r.rows[k];
    const Vec<double, 3> q(row[1], row[2], row[3]);
    bool switched = false;
    if (cell < 0 || !schedule_cell_holds<double, 3>(kSchedule, cell, q)) {
      const int c = schedule_cell<double, 3>(kSchedule, q);
      switched = cell >= 0 && c != cell;
      cell = c;
    }
    if (k == 0 || row[0] < from_t) continue;
    double step = 0.0;
    for (int j = 0; j < 3; ++j) step = std::max(step, std::abs(row[7 + j] - r.rows[k - 1][7 + j]));
    if (switched) {
      ++s.switches;
      s.at_switch = std::max(s.at_switch, step);
    } else {
      s.elsewhere = std::max(s.elsewhere, step);
    }
  }
  return s;
}
}  // namespace

TEST_GROUP(ScheduledNominalInertia){};

// README "Where a constant A_bar stops working": the constant A_bar loses the
// end effector at a -40 and a +15 deg swing (TDE condition above 1 along the
// path); the scheduled one keeps it to under a millimetre, its condition
// under the table's 0.5 all the way.
TEST(ScheduledNominalInertia, SwingsTheConstantAbarLosesAreKept) {
  for (double amplitude : {-40.0, 15.0}) {
    const PaperScenarioOptions o = swing(amplitude);
    const PaperCaseResult constant = run_paper_case(PaperController::osftde, PaperModelError::params_5pct, o,
                                                    constant_nominal(), false);
    const PaperCaseResult scheduled = run_paper_case(PaperController::osftde, PaperModelError::params_5pct, o,
                                                     scheduled_nominal(), false);
    std::printf("\n  swing %+.0f deg: max EE deviation constant %.3e m (condition %.3f), scheduled %.3e m (%.3f)",
                amplitude, constant.max_ee_deviation_m, constant.max_tde_energy_norm, scheduled.max_ee_deviation_m,
                scheduled.max_tde_energy_norm);
    CHECK_FALSE(scheduled.faulted || scheduled.safe_stop);
    CHECK(constant.max_tde_energy_norm > 1.0);
    CHECK(constant.max_ee_deviation_m > 1e-2);
    CHECK(scheduled.max_tde_energy_norm < 0.5);
    CHECK(scheduled.max_ee_deviation_m < 1.5e-3);
  }
}

// At a switch the estimate is recomputed with the new A_bar: the torque
// changes no more than between any two cycles of the swing (measured: 0.033
// N m at 9 switches, 0.040 N m the largest step elsewhere; holding takes about
// 10 N m). Kept across the switch (the old A_bar's estimate with the new
// A_bar), it jumps by (A_bar' - A_bar) q-ddot(t-L) (measured 2.27 N m, 69x),
// and back at the next step.
TEST(ScheduledNominalInertia, SwitchingCellsLeavesNoTorqueJump) {
  PaperScenarioOptions o = swing(-40.0);
  const PaperCaseResult recomputed =
      run_paper_case(PaperController::osftde, PaperModelError::params_5pct, o, scheduled_nominal(), true);
  o.tde_schedule_recompute = false;
  const PaperCaseResult kept =
      run_paper_case(PaperController::osftde, PaperModelError::params_5pct, o, scheduled_nominal(), true);
  const TorqueSteps r = torque_steps(recomputed, o.settle_time), k = torque_steps(kept, o.settle_time);
  std::printf("\n  -40 deg swing, largest torque step: recomputed %.4f N m at %d switches, %.4f N m elsewhere; "
              "kept %.4f N m at %d switches, %.4f N m elsewhere",
              r.at_switch, r.switches, r.elsewhere, k.at_switch, k.switches, k.elsewhere);
  CHECK(r.switches >= 2);
  CHECK_FALSE(recomputed.faulted || kept.faulted);
  CHECK(r.at_switch <= r.elsewhere);
  CHECK(k.at_switch > 20.0 * r.at_switch);
}
