// The Gauss-principle paper's overactuated arm (Sec. III-A2, eqs. 20-24),
// shortened to 1.5 s of simulated time: the reference, the law meeting the
// inverse-dynamics torque through the plant (checked here from core's
// planar_chain functions), the sign of the paper's muscle commands with and
// without pretension, and how the metric moves effort off the biarticular pair.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <nlohmann/json.hpp>

#include "osftde/planar_chain.hpp"
#include "osftde/sim/overactuated_scenario.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using namespace osftde::sim;

namespace {
OveractuatedOptions overactuated_short_options() {
  OveractuatedOptions o;
  o.duration = 1.5;
  return o;
}

const OveractuatedCaseResult& find_case(const std::vector<OveractuatedCaseResult>& cases, const char* name) {
  for (const auto& c : cases)
    if (c.name == name) return c;
  FAIL(name);
  return cases.front();
}

Vec<double, kOveractuatedMaxActuators> row_u(const std::vector<double>& row) {
  Vec<double, kOveractuatedMaxActuators> u;
  for (int i = 0; i < kOveractuatedMaxActuators; ++i) u(i) = row[9 + std::size_t(i)];
  return u;
}
}  // namespace

TEST_GROUP(OveractuatedScenario){};

// q-dot_d and q-ddot_d against central differences; the reference starts at
// rest at q_start and spans q_start .. q_start + a.
TEST(OveractuatedScenario, ReferenceStartsAtRestAndItsDerivativesAreConsistent) {
  const OveractuatedOptions o;
  const OveractuatedTrajectory tr = overactuated_trajectory(o);
  Vec<double, 2> q, qd, qdd, qp, qdp, qddp, qm, qdm, qddm;
  tr.sample(0.0, q, qd, qdd);
  CHECK_TRUE((q - o.q_start).norm() < 1e-15);
  CHECK_TRUE(qd.norm() < 1e-15);
  const double h = 1e-5;
  Vec<double, 2> lo = q, hi = q;
  for (double t = 0.0; t < 6.0; t += 0.0137) {
    tr.sample(t, q, qd, qdd);
    tr.sample(t + h, qp, qdp, qddp);
    tr.sample(t - h, qm, qdm, qddm);
    CHECK_TRUE(((qp - qm) / (2 * h) - qd).norm() < 1e-7);
    CHECK_TRUE(((qdp - qdm) / (2 * h) - qdd).norm() < 1e-6);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  CHECK_TRUE((hi - lo - o.amplitude).norm() < 1e-3);
}

// Every case: no fault, nothing clamped, tracking within 1e-3 rad, and at
// every step D u = M(q) b + C + G (20), b of (17), computed here from the
// rows with planar_chain's mass_matrix and nonlinear_effects.
TEST(OveractuatedScenario, EveryCaseTracksAndItsForcesMeetTheInverseDynamicsTorque) {
  const OveractuatedOptions o = overactuated_short_options();
  const auto cases = run_overactuated_study(o, /*keep_rows=*/true);
  LONGS_EQUAL(5, cases.size());
  const PlanarChain<double, 2> arm = uniform_rod_chain<double, 2>(o.link_length, o.link_mass, o.gravity);
  const OveractuatedTrajectory tr = overactuated_trajectory(o);
  for (const auto& c : cases) {
    CHECK_FALSE(c.faulted);
    LONGS_EQUAL(0, c.clamped_steps);
    LONGS_EQUAL(0, c.mismatch_steps);
    CHECK_TRUE(c.max_error_rad < 1e-3);
    CHECK_TRUE(c.rms_error_rad <= c.max_error_rad);
    LONGS_EQUAL(std::lround(o.duration / o.period), c.rows.size());
    long mismatched = 0;
    double worst = 0.0;
    for (const auto& row : c.rows) {
      const Vec<double, 2> q(row[1], row[2]), qd(row[5], row[6]), tau(row[7], row[8]);
      Vec<double, 2> q_d, qd_d, qdd_d;
      tr.sample(row[0], q_d, qd_d, qdd_d);
      CHECK_TRUE((q_d - Vec<double, 2>(row[3], row[4])).norm() < 1e-15);
      PlanarKinematics<double, 2> kin;
      forward_kinematics(arm, q, kin);
      const Vec<double, 2> b = qdd_d + o.kd * (qd_d - qd) + o.kp * (q_d - q);  // (17)
      const Vec<double, 2> tau_id = mass_matrix(arm, kin) * b + nonlinear_effects(arm, kin, qd);
      const Vec<double, 2> du = c.actuation * row_u(row);
      CHECK_TRUE((du - tau).norm() <= 1e-12 * (1.0 + tau.norm()));  // the plant got D u
      const double err = (du - tau_id).cwiseAbs().maxCoeff() / (1.0 + tau_id.cwiseAbs().maxCoeff());
      worst = std::max(worst, err);
      if (!(err <= 1e-9)) ++mismatched;
    }
    LONGS_EQUAL(0, mismatched);
    CHECK_TRUE(worst < 1e-9);
  }
}

// The paper's (23)-(24) gives each pair (-tau/2l, +tau/2l): one pushes; the
// pretension u1 = c 1 keeps every command >= 0 along the run.
TEST(OveractuatedScenario, ThePaperLawPushesAndThePretensionKeepsEveryActuatorPulling) {
  const OveractuatedOptions o = overactuated_short_options();
  const auto cases = run_overactuated_study(o, /*keep_rows=*/true);
  const auto& paper = find_case(cases, "pairs_identity");
  const auto& tensed = find_case(cases, "pairs_pretension");
  CHECK_TRUE(paper.min_u < 0.0);
  CHECK_TRUE(paper.negative_steps > paper.steps / 2);
  for (const auto& row : paper.rows) {
    const auto u = row_u(row);
    CHECK_TRUE(std::abs(u(0) + u(1)) <= 1e-9 * (1.0 + std::abs(u(0))));  // D^+ of a pair: equal and opposite
    CHECK_TRUE(std::abs(u(2) + u(3)) <= 1e-9 * (1.0 + std::abs(u(2))));
  }
  const double c = o.pretension_margin * -paper.min_u;
  CHECK_TRUE((tensed.pretension.head<4>() - Vec<double, 4>::Constant(c)).norm() <= 1e-12 * c);
  CHECK_TRUE(tensed.min_u >= 0.0);
  LONGS_EQUAL(0, tensed.negative_steps);
  for (const auto& row : tensed.rows) CHECK_TRUE(row_u(row).minCoeff() >= 0.0);
  // The pretension is in D's null space: the joints move as without it.
  CHECK_TRUE(std::abs(tensed.rms_error_rad - paper.rms_error_rad) < 1e-9);
}

// Penalising the biarticular pair (w = 10) or weighting by the limits (its
// u_max is the smallest) moves effort off it, against N = I; all three track.
TEST(OveractuatedScenario, TheMetricMovesEffortOffThePenalisedBiarticularPair) {
  const auto cases = run_overactuated_study(overactuated_short_options(), /*keep_rows=*/false);
  const auto& identity = find_case(cases, "biarticular_identity");
  const auto& limit = find_case(cases, "biarticular_limit_weighted");
  const auto& penalised = find_case(cases, "biarticular_penalised");
  CHECK_TRUE(identity.biarticular_effort > 0.0);
  CHECK_TRUE(penalised.biarticular_effort < 0.5 * identity.biarticular_effort);
  CHECK_TRUE(penalised.biarticular_torque_share < identity.biarticular_torque_share);
  CHECK_TRUE(limit.biarticular_effort < identity.biarticular_effort);
  CHECK_TRUE(penalised.peak_u(4) < identity.peak_u(4));
  // N = I is the least sum u^2 of all: the others cost more of it.
  CHECK_TRUE(identity.effort < penalised.effort);
  CHECK_TRUE(identity.effort < limit.effort);
  // The pairs alone (P = 4) cost more than with the biarticular pair's help.
  CHECK_TRUE(identity.effort < find_case(cases, "pairs_identity").effort);
}

// The JSON is one object (the caller embeds it as a value: no trailing newline
// or comma) with a row per case; the CSV has the header and a line per step.
TEST(OveractuatedScenario, JsonIsOneObjectAndCsvHasAHeaderAndARowPerStep) {
  OveractuatedOptions o;
  o.duration = 0.05;
  const auto cases = run_overactuated_study(o, /*keep_rows=*/true);
  const std::string json = overactuated_json(cases, o).dump(1);
  CHECK_EQUAL('{', json.front());
  CHECK_EQUAL('}', json.back());
  long depth = 0, cases_seen = 0;
  for (std::size_t i = 0; i < json.size(); ++i) {
    depth += json[i] == '{' ? 1 : json[i] == '}' ? -1 : 0;
    CHECK_TRUE(depth >= 0);
    if (depth == 0) CHECK_EQUAL(json.size() - 1, i);  // closes only at the end
    if (json.compare(i, 8, "\"case\": ") == 0) ++cases_seen;
  }
  LONGS_EQUAL(5, cases_seen);
  CHECK_TRUE(json.find("inf") == std::string::npos && json.find("nan") == std::string::npos);

  const std::string path = "overactuated_test_case.csv";
  CHECK_TRUE(write_overactuated_csv(path, cases.back()));
  std::FILE* csv = std::fopen(path.c_str(), "r");
  CHECK_TRUE(csv != nullptr);
  long lines = 0, commas_first = 0;
  for (int ch = std::fgetc(csv); ch != EOF; ch = std::fgetc(csv)) {
    if (ch == '\n') ++lines;
    if (ch == ',' && lines == 0) ++commas_first;
  }
  std::fclose(csv);
  std::remove(path.c_str());
  LONGS_EQUAL(OveractuatedCaseResult::columns().size() - 1, commas_first);
  LONGS_EQUAL(cases.back().rows.size() + 1, lines);
}
