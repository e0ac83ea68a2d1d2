#include "osftde/sim/overactuated_scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "osftde/controllers/overactuated.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/csv.hpp"
#include "osftde/sim/planar_plant.hpp"
#include "osftde/sim/printf_text.hpp"

namespace osftde::sim {

namespace {
using Arm = PlanarChain<double, 2>;

template <int P>
struct CaseSpec {
  const char* name;
  Mat<double, 2, P> actuation;
  Vec<double, P> metric, pretension, limit;
};

template <int P>
Vec<double, P> head(const ActuatorVec& v) {
  return v.template head<P>();
}

template <int P>
ActuatorVec padded(const Vec<double, P>& v) {
  ActuatorVec out = ActuatorVec::Zero();
  out.template head<P>() = v;
  return out;
}

// D of (21), one agonist-antagonist pair per joint on moment arm l.
Mat<double, 2, 4> pair_actuation(double l) {
  Mat<double, 2, 4> d;
  d << -l, l, 0, 0, 0, 0, -l, l;  // (21)
  return d;
}

// The pairs of (21) and a biarticular pair, moment arms lb0 at the shoulder, lb1 at the elbow.
Mat<double, 2, 6> biarticular_actuation(double l, const Vec<double, 2>& lb) {
  Mat<double, 2, 6> d;
  d << -l, l, 0, 0, -lb(0), lb(0), 0, 0, -l, l, -lb(1), lb(1);
  return d;
}

template <int P>
OveractuatedCaseResult run_case(const CaseSpec<P>& spec, const OveractuatedOptions& o, bool keep_rows) {
  using Controller = OveractuatedController<Arm, P>;
  const Arm arm = uniform_rod_chain<double, 2>(o.link_length, o.link_mass, o.gravity);
  typename Controller::Config cc;
  cc.model = arm;
  cc.actuation = spec.actuation;
  cc.metric = spec.metric;
  cc.pretension = spec.pretension;
  cc.actuator_limit = spec.limit;
  cc.gains.kp.setConstant(o.kp);
  cc.gains.kv.setConstant(o.kd);
  Controller controller(cc);

  typename PlanarPlant<double, 2>::Config pc;
  pc.model = arm;
  pc.period = o.period;
  pc.substeps = o.substeps;
  PlanarPlant<double, 2> plant(pc);
  plant.reset(o.q_start);
  const OveractuatedTrajectory trajectory = overactuated_trajectory(o);

  OveractuatedCaseResult r;
  r.name = spec.name;
  r.actuators = P;
  r.actuation.template leftCols<P>() = spec.actuation;
  r.metric = padded<P>(spec.metric);
  r.pretension = padded<P>(spec.pretension);
  r.limit = padded<P>(spec.limit);
  r.min_u = INFINITY;
  r.max_u = -INFINITY;
  const long steps = std::lround(o.duration / o.period);
  double error_sq = 0.0, total_sq = 0.0, biarticular_sq = 0.0, torque_norm = 0.0, biarticular_torque_norm = 0.0;
  PlanarKinematics<double, 2> kin;
  for (long k = 0; k < steps; ++k) {
    const double t = double(k) * o.period;
    const JointMeasurement<double, 2> m = plant.measure();
    TaskReference<double, 2> ref;
    trajectory.sample(t, ref.position, ref.velocity, ref.acceleration);
    const StepOutput<double, P> out = controller.step(m, ref);
    const Vec<double, P>& u = out.torque;
    const Vec<double, 2> tau = spec.actuation * u;  // the joint torque of the commanded forces, (20)'s left side

    const double e = (ref.position - m.q).norm();
    error_sq += e * e;
    r.max_error_rad = std::max(r.max_error_rad, e);
    r.effort += u.squaredNorm() * o.period;
    total_sq += u.squaredNorm();
    for (int i = 0; i < P; ++i) r.peak_u(i) = std::max(r.peak_u(i), std::abs(u(i)));
    r.min_u = std::min(r.min_u, u.minCoeff());
    r.max_u = std::max(r.max_u, u.maxCoeff());
    if ((u.array() < 0.0).any()) ++r.negative_steps;
    if constexpr (P == kOveractuatedMaxActuators) {
      biarticular_sq += u.template tail<2>().squaredNorm();
      r.biarticular_effort += u.template tail<2>().squaredNorm() * o.period;
      biarticular_torque_norm += (spec.actuation.template rightCols<2>() * u.template tail<2>()).norm();
    }
    torque_norm += tau.norm();

    if (is_fault(out.status)) {
      if (!r.faulted) r.fault = to_string(out.status);
      r.faulted = true;
    } else if (out.status == StepStatus::torque_saturated) {
      ++r.clamped_steps;
    } else {
      // The inverse-dynamics torque M(q) b + C + G, b = q-ddot_d + K_D (q-dot_d - q-dot) + K_P (q_d - q) (17), (20).
      forward_kinematics(arm, m.q, kin);
      const Vec<double, 2> b = ref.acceleration + o.kd * (ref.velocity - m.qd) + o.kp * (ref.position - m.q);
      const Vec<double, 2> tau_id = mass_matrix(arm, kin) * b + nonlinear_effects(arm, kin, m.qd);
      const double mismatch = (tau - tau_id).cwiseAbs().maxCoeff() / (1.0 + tau_id.cwiseAbs().maxCoeff());
      r.max_mismatch = std::max(r.max_mismatch, mismatch);
      if (!(mismatch <= o.mismatch_tolerance)) ++r.mismatch_steps;
    }
    if (keep_rows) {
      std::vector<double> row{t,        m.q(0),   m.q(1), ref.position(0), ref.position(1), m.qd(0), m.qd(1),
                              tau(0),   tau(1)};
      for (int i = 0; i < kOveractuatedMaxActuators; ++i) row.push_back(i < P ? u(i) : 0.0);
      r.rows.push_back(std::move(row));
    }
    plant.step(tau);
  }
  r.steps = steps;
  if (steps <= 0) r.min_u = r.max_u = 0.0;  // no step: no command (and no inf in the JSON)
  r.rms_error_rad = steps > 0 ? std::sqrt(error_sq / double(steps)) : 0.0;
  r.biarticular_effort_share = total_sq > 0.0 ? biarticular_sq / total_sq : 0.0;
  r.biarticular_torque_share = torque_norm > 0.0 ? biarticular_torque_norm / torque_norm : 0.0;
  return r;
}
}  // namespace

void OveractuatedTrajectory::sample(double t, Vec<double, 2>& q, Vec<double, 2>& qd, Vec<double, 2>& qdd) const {
  for (int i = 0; i < 2; ++i) {  // q_d = q_start + a (1 - cos(omega t)) / 2
    const double w = omega(i), half = 0.5 * amplitude(i);
    q(i) = q_start(i) + half * (1.0 - std::cos(w * t));
    qd(i) = half * w * std::sin(w * t);
    qdd(i) = half * w * w * std::cos(w * t);
  }
}

OveractuatedTrajectory overactuated_trajectory(const OveractuatedOptions& o) {
  OveractuatedTrajectory t;
  t.q_start = o.q_start;
  t.amplitude = o.amplitude;
  for (int i = 0; i < 2; ++i) t.omega(i) = 2.0 * kPi / o.cycle_time(i);
  return t;
}

std::vector<std::string> OveractuatedCaseResult::columns() {
  std::vector<std::string> c{"t", "q0", "q1", "q_d0", "q_d1", "qd0", "qd1", "tau0", "tau1"};
  for (int i = 0; i < kOveractuatedMaxActuators; ++i) c.push_back("u" + std::to_string(i));
  return c;
}

std::vector<OveractuatedCaseResult> run_overactuated_study(const OveractuatedOptions& o, bool keep_rows) {
  std::vector<OveractuatedCaseResult> cases;
  const Vec<double, 4> pair_limit = head<4>(o.actuator_limit);
  const Vec<double, 4> ones4 = Vec<double, 4>::Ones();
  CaseSpec<4> pairs{"pairs_identity", pair_actuation(o.moment_arm), ones4, Vec<double, 4>::Zero(), pair_limit};
  cases.push_back(run_case(pairs, o, keep_rows));  // (23)-(24)
  // The pretension u1 = c 1 (D 1 = 0 for the pairs, so D u is unchanged and u = c 1 + D^+ tau):
  // c lifts the most negative command of the paper's law above zero, with a margin.
  pairs.name = "pairs_pretension";
  pairs.pretension = ones4 * (o.pretension_margin * std::max(0.0, -cases.front().min_u));
  cases.push_back(run_case(pairs, o, keep_rows));

  const Vec<double, 6> ones6 = Vec<double, 6>::Ones();
  CaseSpec<6> bi{"biarticular_identity", biarticular_actuation(o.moment_arm, o.biarticular_arm), ones6,
                 Vec<double, 6>::Zero(), o.actuator_limit};
  cases.push_back(run_case(bi, o, keep_rows));
  bi.name = "biarticular_limit_weighted";
  bi.metric = o.actuator_limit.cwiseAbs2().cwiseInverse();  // N = diag(1 / u_max^2)
  cases.push_back(run_case(bi, o, keep_rows));
  bi.name = "biarticular_penalised";
  bi.metric = ones6;
  bi.metric.tail<2>().setConstant(o.biarticular_penalty);
  cases.push_back(run_case(bi, o, keep_rows));
  return cases;
}

void print_overactuated_study(std::FILE* f, const std::vector<OveractuatedCaseResult>& cases) {
  std::fprintf(f, "\nGauss-principle paper, Sec. III-A2 (eqs. 20-24): the overactuated 2-DOF arm, joint tracking\n");
  std::fprintf(f, "%-27s %2s %10s %10s %11s %9s %9s %7s %7s %8s %8s %7s  %s\n", "case", "P", "rms [rad]", "max [rad]",
               "effort", "min u [N]", "max u [N]", "neg.", "clamp", "mismatch", "bi. eff.", "bi. tau", "peak |u| [N]");
  for (const auto& r : cases) {
    std::fprintf(f, "%-27s %2d %10.3e %10.3e %11.4e %9.2f %9.2f %7ld %7ld %8ld %8.3f %7.3f ", r.name.c_str(),
                 r.actuators, r.rms_error_rad, r.max_error_rad, r.effort, r.min_u, r.max_u, r.negative_steps,
                 r.clamped_steps, r.mismatch_steps, r.biarticular_effort_share, r.biarticular_torque_share);
    for (int i = 0; i < r.actuators; ++i) std::fprintf(f, " %.1f", r.peak_u(i));
    std::fprintf(f, "%s%s\n", r.faulted ? "  FAULT " : "", r.fault.c_str());
  }
  std::fprintf(f, "(effort: sum |u|^2 dt [N^2 s]; neg.: steps with some u < 0; mismatch: unclamped steps with "
                  "D u != M b + C + G; bi.: the biarticular pair's share of sum u^2 and of sum |tau|)\n");
}

namespace {
// The first n entries of a vector.
nlohmann::ordered_json first(const ActuatorVec& v, int n) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (int i = 0; i < n; ++i) a.push_back(v(i));
  return a;
}
}  // namespace

nlohmann::ordered_json overactuated_json(const std::vector<OveractuatedCaseResult>& cases, const OveractuatedOptions& o) {
  using Json = nlohmann::ordered_json;
  const Json scenario = {
      {"paper", "Peters et al. 2005, Sec. III-A2, eqs. 20-24"},
      {"arm", printf_text("2 uniform rods, %.3f m, %.3f kg, gravity %.2f m/s^2 along -y in the plane", o.link_length,
                   o.link_mass, o.gravity)},
      {"control_hz", 1.0 / o.period},
      {"plant", printf_text("RK4, %d sub-steps per period, tau = D u", o.substeps)},
      {"duration_s", o.duration},
      {"trajectory", "q_d = q_start + a (1 - cos(2 pi t / T)) / 2"},
      {"q_start_rad", {o.q_start(0), o.q_start(1)}},
      {"amplitude_rad", {o.amplitude(0), o.amplitude(1)}},
      {"cycle_time_s", {o.cycle_time(0), o.cycle_time(1)}},
      {"kp", o.kp},
      {"kd", o.kd},
      {"moment_arm_m", o.moment_arm},
      {"biarticular_arm_m", {o.biarticular_arm(0), o.biarticular_arm(1)}},
      {"pretension_rule", printf_text("c = %.3g x (-min u of pairs_identity)", o.pretension_margin)},
      {"biarticular_penalty", o.biarticular_penalty},
      {"mismatch_tolerance", o.mismatch_tolerance}};
  Json out_cases = Json::array();
  for (const auto& r : cases) {
    const int p = r.actuators;
    Json actuation = Json::array();
    for (int row = 0; row < 2; ++row) {
      Json line = Json::array();
      for (int i = 0; i < p; ++i) line.push_back(r.actuation(row, i));
      actuation.push_back(std::move(line));
    }
    out_cases.push_back({{"case", r.name},
                         {"actuators", p},
                         {"actuation", std::move(actuation)},
                         {"metric", first(r.metric, p)},
                         {"pretension_n", first(r.pretension, p)},
                         {"actuator_limit_n", first(r.limit, p)},
                         {"steps", r.steps},
                         {"rms_error_rad", r.rms_error_rad},
                         {"max_error_rad", r.max_error_rad},
                         {"effort_n2s", r.effort},
                         {"min_u_n", r.min_u},
                         {"max_u_n", r.max_u},
                         {"negative_steps", r.negative_steps},
                         {"clamped_steps", r.clamped_steps},
                         {"faulted", r.faulted},
                         {"fault", r.fault},
                         {"mismatch_steps", r.mismatch_steps},
                         {"max_mismatch", r.max_mismatch},
                         {"biarticular_effort_n2s", r.biarticular_effort},
                         {"biarticular_effort_share", r.biarticular_effort_share},
                         {"biarticular_torque_share", r.biarticular_torque_share},
                         {"peak_u_n", first(r.peak_u, p)}});
  }
  return {{"scenario", scenario}, {"cases", std::move(out_cases)}};
}

bool write_overactuated_csv(const std::string& path, const OveractuatedCaseResult& r) {
  return write_rows_csv(path, OveractuatedCaseResult::columns(), r.rows, 9);
}

}  // namespace osftde::sim
