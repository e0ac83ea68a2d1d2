// The contact scenarios (sim/contact_scenario.hpp), short, through the
// firmware's loop, against what can be computed without them: the static
// force F_d; the impedance's yield to sliding friction, mu F_d / K_d in the
// plane (Coulomb's law and (19) at steady sliding); the target impedance
// identified back from the run; and the two findings of the full table: the
// hybrid law is feedforward in force (a model error is a force error), and
// OSFTDE's implicit force without the sensor winds the force up to the torque
// limit (the time-delay estimate absorbs the contact force it should control).
#include <algorithm>
#include <cmath>

#include "osftde/sim/contact_scenario.hpp"
#include "osftde/sim/gauss_nominal_inertia.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using namespace osftde::sim;

namespace {
ContactScenarioOptions contact_short_options() {
  ContactScenarioOptions o;
  o.hold_time = 0.1;
  o.approach_time = 0.6;
  o.slide_start = 1.2;
  o.circle_ramp = 0.5;
  o.circle_period = 2.0;
  return o;
}
constexpr double kShortEnd = 2.2;  // 0.5 s of the circle scored
}  // namespace

TEST_GROUP(ContactScenario){};

// OSFTDE, implicit force along the normal with the sensor, 10 % model error:
// the force settles at F_d and holds it while the tool slides, and in the
// plane the impedance yields to friction by mu F_d / K_d.
TEST(ContactScenario, ImplicitForceHoldsTheForceAndYieldsToFrictionByItsImpedance) {
  const ContactScenarioOptions o = contact_short_options();
  const GaussNominalInertia nominal = gauss_nominal_inertia(GaussModelError::alternating_10pct);
  const ContactCaseResult r = run_press_and_slide(ContactController::osftde_implicit_force,
                                                  GaussModelError::alternating_10pct, o, nominal, false, kShortEnd);
  CHECK_FALSE(r.faulted || r.safe_stop || r.force_alarm);
  LONGS_EQUAL(0, r.saturated_steps);
  CHECK_TRUE(r.first_contact_s > 0.0 && r.first_contact_s < o.hold_time + 0.3);
  CHECK_TRUE(std::abs(r.settle_force_error_n) < 0.05);
  CHECK_TRUE(r.rms_force_error_n < 0.1);
  LONGS_EQUAL(0, r.lost_contact_steps);
  const double yield = o.friction_coefficient * o.desired_force / o.impedance_stiffness;  // 1.5 mm
  CHECK_TRUE(std::abs(r.rms_plane_error_m - yield) < 0.15 * yield);
  CHECK_TRUE(r.min_apparent_mass_kg > r.stated_apparent_mass_kg);  // the sub-step rule's bound held
}

// Gauss hybrid (corrected (46)) switched on at contact: feedforward in force
// (it reads no sensor), so the 10 % model error shows as a static force
// error, while the force stays near F_d.
TEST(ContactScenario, HybridIsFeedforwardInForceSoAModelErrorIsAForceError) {
  const ContactScenarioOptions o = contact_short_options();
  const GaussNominalInertia unused;
  const ContactCaseResult exact =
      run_press_and_slide(ContactController::gauss_hybrid, GaussModelError::none, o, unused, false, o.slide_start);
  const ContactCaseResult wrong = run_press_and_slide(ContactController::gauss_hybrid,
                                                      GaussModelError::alternating_10pct, o, unused, false, o.slide_start);
  for (const ContactCaseResult* r : {&exact, &wrong}) {
    CHECK_FALSE(r->faulted || r->safe_stop || r->force_alarm);
    CHECK_TRUE(r->switch_time_s > 0.0 && r->switch_time_s < o.slide_start - 0.3);
  }
  CHECK_TRUE(std::abs(exact.settle_force_error_n) < 0.05);
  CHECK_TRUE(std::abs(wrong.settle_force_error_n) > 0.3);
  CHECK_TRUE(std::abs(wrong.settle_force_error_n) < 0.2 * o.desired_force);
}

// Without the sensor, (24) has nothing that sees the force: on the table the
// estimate keeps adding torque until the limit; the envelope holds the torque
// (never beyond the limit), not the force.
TEST(ContactScenario, ImplicitForceWithoutTheSensorWindsTheForceUpToTheTorqueLimit) {
  const ContactScenarioOptions o = contact_short_options();
  const GaussNominalInertia nominal = gauss_nominal_inertia(GaussModelError::none);
  const ContactCaseResult r = run_press_and_slide(ContactController::osftde_implicit_force_unsensed,
                                                  GaussModelError::none, o, nominal, true, 1.0);
  CHECK_TRUE(r.max_normal_force_n > 5.0 * o.desired_force);
  CHECK_TRUE(r.force_alarm);
  CHECK_TRUE(r.saturated_steps > 0);
  const auto cols = ContactCaseResult::columns();
  const std::size_t tau0 = 15;  // t, q0..q6, qd0..qd6, then tau0..tau6
  CHECK_TRUE(cols[tau0] == "tau0");
  for (const auto& row : r.rows)
    for (int j = 0; j < 7; ++j) CHECK_TRUE(std::abs(row[tau0 + j]) <= o.panda.torque_limit(j));
}

// Impedance without the sensor is the position law (21): the estimate holds
// the tool at x_d, below the surface by F_d / k + F_d / K_d, so the table
// pushes with k (F_d / k + F_d / K_d) = F_d (1 + k / K_d), 16 F_d here.
TEST(ContactScenario, ImpedanceWithoutTheSensorPressesAsPositionControlIntoTheTable) {
  const ContactScenarioOptions o = contact_short_options();
  const GaussNominalInertia nominal = gauss_nominal_inertia(GaussModelError::none);
  const ContactCaseResult r = run_press_and_slide(ContactController::osftde_impedance_unsensed, GaussModelError::none,
                                                  o, nominal, false, o.slide_start);
  const double expected = o.desired_force * o.table_stiffness / o.impedance_stiffness;  // F_n - F_d
  CHECK_TRUE(std::abs(r.settle_force_error_n / expected - 1.0) < 0.01);
}

// Pressing on a wall of known stiffness, the impedance identified back from
// the run (least squares of (19) along the normal) is the target one.
TEST(ContactScenario, ImpedanceIdentifiedFromTheRunIsTheTarget) {
  const ContactScenarioOptions o = contact_short_options();
  FidelityOptions f;
  f.duration = 1.0;
  const GaussNominalInertia nominal = gauss_nominal_inertia(GaussModelError::none);
  const FidelityResult r = run_impedance_fidelity(ContactController::osftde_impedance, GaussModelError::none, o, f, nominal);
  CHECK_FALSE(r.faulted || r.safe_stop);
  CHECK_TRUE(std::abs(r.stiffness / o.impedance_stiffness - 1.0) < 0.02);
  CHECK_TRUE(std::abs(r.damping / o.impedance_damping() - 1.0) < 0.05);
  CHECK_TRUE(std::abs(r.inertia / o.impedance_mass - 1.0) < 0.1);
  CHECK_TRUE(r.fit_rms_n < 0.05 * r.force_rms_n);
}

// The loop's contact-force supervisor (hal::SafetyEnvelope::force_limit) is
// what stops the law above: with 50 N stated, the same run stops with
// contact_force_limit and commands zero torque within 3 cycles of the true
// force crossing the limit (the sensor's filter and the sample between;
// measured: in the same cycle, the force peaking at 56.4 N). What follows is
// the arm's weight on the table: the in-process drives have no brake, so
// their quick stop is zero torque. A stated limit without a
// sensor cannot be watched: the task stops at its first running cycle
// (force_sensor_lost).
TEST(ContactScenario, ForceLimitOfTheEnvelopeStopsTheUnsensedWindUp) {
  ContactScenarioOptions o = contact_short_options();
  o.force_limit = 50.0;
  const GaussNominalInertia nominal = gauss_nominal_inertia(GaussModelError::none);
  const ContactCaseResult r = run_press_and_slide(ContactController::osftde_implicit_force_unsensed,
                                                  GaussModelError::none, o, nominal, true, 0.4);
  CHECK_TRUE(r.safe_stop);
  CHECK(r.stop_reason == hal::SafeStopReason::contact_force_limit);
  const auto cols = ContactCaseResult::columns();
  const auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(cols.begin(), cols.end(), name) - cols.begin());
  };
  const std::size_t tau0 = column("tau0"), force = column("force_n");
  CHECK_TRUE(force < cols.size() && tau0 == 15);
  double crossed = -1.0, zero_from = -1.0;
  for (const auto& row : r.rows) {
    if (crossed < 0.0 && row[force] > o.force_limit) crossed = row[0];
    bool zero = true;
    for (int j = 0; j < 7; ++j) zero = zero && row[tau0 + j] == 0.0;
    if (!zero) zero_from = -1.0;
    else if (zero_from < 0.0 && row[0] > 0.0) zero_from = row[0];
  }
  CHECK_TRUE(crossed > 0.0);
  CHECK_TRUE(zero_from >= crossed && zero_from <= crossed + 3.5e-3);  // zero torque to the end, 3 cycles at most

  o.force_sensor = false;
  const ContactCaseResult blind = run_press_and_slide(ContactController::osftde_implicit_force_unsensed,
                                                      GaussModelError::none, o, nominal, true, 0.05);
  CHECK(blind.stop_reason == hal::SafeStopReason::force_sensor_lost);
  for (const auto& row : blind.rows)  // nothing commanded from the first cycle on
    for (int j = 0; j < 7; ++j) CHECK_TRUE(row[tau0 + j] == 0.0);
}
