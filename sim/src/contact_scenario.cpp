#include "osftde/sim/contact_scenario.hpp"
#include "osftde/sim/csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <type_traits>

#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/sim/gauss_loop_parts.hpp"
#include "osftde/sim/in_process_loop.hpp"
#include "osftde/sim/planar_plant.hpp"

namespace osftde::sim {

namespace {
using Panda = SpatialChain<double, 7>;
using Refs = std::tuple<TaskReference<double, 3>>;
using Interaction = TaskInteraction<double, 3>;
using Plant = SpatialPlant<double, 7>;

// Control 1 kHz, supervision 100 Hz, telemetry 10 Hz (the figure eight's).
constexpr hal::StaticSchedule<3> kContactSchedule{
    1'000'000, 100, {{{"control", 1, 600'000}, {"supervision", 10, 100'000}, {"telemetry", 100, 200'000}}}};
static_assert(kContactSchedule.valid(), "the contact scenario's schedule must fit its tick");

// Minimum-jerk blend from a to b over [t0, t0 + T]: s = (t - t0) / T,
// x = a + (b - a)(10 s^3 - 15 s^4 + 6 s^5), with its first two derivatives.
void min_jerk(double t, double t0, double duration, double a, double b, double& x, double& xd, double& xdd) {
  const double s = std::clamp((t - t0) / duration, 0.0, 1.0);
  const double s2 = s * s, s3 = s2 * s;
  const double inside = (t > t0 && t < t0 + duration) ? 1.0 : 0.0;
  x = a + (b - a) * s3 * (10.0 - 15.0 * s + 6.0 * s2);
  xd = inside * (b - a) * 30.0 * s2 * (1.0 - 2.0 * s + s2) / duration;
  xdd = inside * (b - a) * 60.0 * s * (1.0 - 3.0 * s + 2.0 * s2) / (duration * duration);
}

TargetImpedance<double, 3> target_impedance(const ContactScenarioOptions& o) {
  TargetImpedance<double, 3> z;
  z.inertia = o.impedance_mass * Mat<double, 3, 3>::Identity();
  z.damping = o.impedance_damping() * Mat<double, 3, 3>::Identity();
  z.stiffness = o.impedance_stiffness * Mat<double, 3, 3>::Identity();
  return z;
}

// Position gains of the same impedance, (22): K_p = Lambda_d^-1 K_d, K_v = Lambda_d^-1 B_d.
PositionGains<double, 3> impedance_gains(const ContactScenarioOptions& o) {
  PositionGains<double, 3> g;
  g.kp.setConstant(o.impedance_stiffness / o.impedance_mass);
  g.kv.setConstant(o.impedance_damping() / o.impedance_mass);
  return g;
}

bool is_gauss(ContactController c) {
  return c == ContactController::gauss_impedance || c == ContactController::gauss_hybrid;
}
bool is_implicit_force(ContactController c) {
  return c == ContactController::osftde_implicit_force || c == ContactController::osftde_implicit_force_unsensed;
}

// The interaction each controller starts with (gauss_hybrid: its approach).
Interaction initial_interaction(ContactController c, const ContactScenarioOptions& o) {
  Interaction ia;
  ia.impedance = target_impedance(o);
  ia.mode = is_implicit_force(c) ? TaskMode::implicit_force : TaskMode::impedance;
  ia.sensed = c != ContactController::osftde_impedance_unsensed && c != ContactController::osftde_implicit_force_unsensed;
  if (is_implicit_force(c)) {
    ia.constraint_normal = Vec<double, 3>::UnitZ();                     // (24) along the table's normal
    ia.desired_force = Vec<double, 3>(0.0, 0.0, -o.desired_force);      // F_eid, on the table
  }
  return ia;
}

// gauss_hybrid after the switch: the plane z = const, n into the table,
// F_d = F_d n on the table.
Interaction hybrid_interaction(const ContactScenarioOptions& o) {
  Interaction ia;
  ia.mode = TaskMode::hybrid;
  ia.constraint_normal = -Vec<double, 3>::UnitZ();
  ia.normal_force = o.desired_force;
  return ia;
}

ContactModel<double> table_contact(const ContactScenarioOptions& o, double table_z, double stiffness, double damping,
                                   double mu) {
  ContactModel<double> c;
  c.enabled = true;
  c.plane.point = Vec3<double>(0.0, 0.0, table_z);
  c.plane.normal = Vec3<double>::UnitZ();
  c.stiffness = stiffness;
  c.damping = damping;
  c.friction_coefficient = mu;
  c.tangential_stiffness = o.tangential_stiffness;
  c.tangential_damping = o.tangential_damping;
  return c;
}

// The Panda with the table (or wall) and the flange's sensor. The sub-step
// rule (contact.hpp) needs a lower bound of the tool's apparent mass: half the
// smallest of the three axes' at the rest posture (the run's own minimum is
// reported beside it, so a bound that does not hold shows).
Plant contact_plant(const GaussCaseModels& models, const ContactScenarioOptions& o, ContactModel<double> contact,
                    double& stated_mass) {
  Plant::Config pc;
  pc.model = models.plant;
  pc.period = o.panda.period;
  const Plant free_arm(pc);
  double m = INFINITY;
  for (int i = 0; i < 3; ++i) m = std::min(m, free_arm.apparent_mass(o.panda.rest_posture, Vec3<double>::Unit(i)));
  contact.min_apparent_mass = 0.5 * m;
  stated_mass = contact.min_apparent_mass;
  pc.contact = contact;
  pc.substeps = std::max(o.panda.substeps, required_substeps(contact, pc.period));
  pc.force_sensor.enabled = o.force_sensor;
  pc.force_sensor.noise_std << Vec3<double>::Constant(o.sensor_noise_force), Vec3<double>::Constant(o.sensor_noise_moment);
  pc.force_sensor.filter_cutoff = o.sensor_cutoff;
  Plant plant(pc);
  plant.reset(o.panda.rest_posture);
  return plant;
}

// Runs one controller through the firmware's loop; `each(t, controller, task)`
// after every cycle (plant time t).
template <typename Controller, typename Refer, typename Each>
InProcessRunStats run_contact_loop(Controller& controller, Plant& plant, const ContactScenarioOptions& o,
                                   double end_time, Refer&& refer, Each&& each) {
  Refs refs;
  auto references_at = [&](hal::TimeNs stamp) -> const Refs& {
    auto& r = std::get<0>(refs);
    refer(static_cast<double>(stamp) * 1e-9, r);
    return refs;
  };
  auto after_cycle = [&](const Vec<double, 7>& tau, const auto& task) { each(tau, controller, task); };
  ScenarioClock clock(/*realtime=*/false);
  const auto steps = static_cast<std::uint64_t>(std::llround(end_time / o.panda.period));
  hal::SafetyEnvelope<double, 7> envelope = gauss_envelope(o.panda);
  envelope.force_limit = o.force_limit;
  return run_in_process_loop(clock, plant, controller, envelope, kContactSchedule, steps + 1, references_at,
                             after_cycle);
}

// Builds the controller a row names and hands it to `run`.
template <typename Run>
void with_controller(ContactController c, const GaussCaseModels& models, const ContactScenarioOptions& o,
                     const GaussNominalInertia& nominal, Run&& run) {
  if (is_gauss(c)) {
    PandaGauss::Config gc = gauss_controller_config(models, o.panda, GaussMetric::inverse_inertia);
    std::get<0>(gc.gains) = impedance_gains(o);  // the hybrid's in-plane (21)
    std::get<0>(gc.interaction) = initial_interaction(c, o);
    PandaGauss controller(gc);
    run(controller);
  } else {
    PandaOsftde::Config oc = gauss_osftde(models, o.panda, nominal).config();
    std::get<0>(oc.gains) = impedance_gains(o);
    std::get<0>(oc.interaction) = initial_interaction(c, o);
    PandaOsftde controller(oc);
    run(controller);
  }
}

// The tool point at the rest posture, on the true arm.
Vec3<double> rest_tool_position(const GaussCaseModels& models, const ContactScenarioOptions& o) {
  SpatialKinematics<double, 7> kin;
  forward_kinematics(models.plant, o.panda.rest_posture, kin);
  return kin.tool_position;
}

double base_normal_force(const Mat3<double>& rotation, const WrenchMeasurement<double>& w) {
  return -(rotation * w.force)(2);  // F_n = -F_e,z: the table pushes up
}
}  // namespace

double ContactScenarioOptions::impedance_damping() const {
  return 2.0 * impedance_damping_ratio * std::sqrt(impedance_stiffness * impedance_mass);
}

const char* to_string(ContactController c) {
  switch (c) {
    case ContactController::gauss_impedance: return "gauss_impedance";
    case ContactController::gauss_hybrid: return "gauss_hybrid";
    case ContactController::osftde_impedance: return "osftde_impedance";
    case ContactController::osftde_impedance_unsensed: return "osftde_impedance_unsensed";
    case ContactController::osftde_implicit_force: return "osftde_implicit_force";
    case ContactController::osftde_implicit_force_unsensed: return "osftde_implicit_force_unsensed";
  }
  return "unknown";
}

std::vector<std::string> ContactCaseResult::columns() {
  std::vector<std::string> c{"t"};
  for (const char* p : {"q", "qd", "tau"})
    for (int i = 0; i < 7; ++i) c.push_back(std::string(p) + std::to_string(i));
  for (const char* p : {"x", "y", "z", "x_d", "y_d", "z_d", "error_m", "force_n", "force_t", "force_measured_n",
                        "force_d", "sliding", "hybrid"})
    c.push_back(p);
  return c;
}

ContactCaseResult run_press_and_slide(ContactController which, GaussModelError err, const ContactScenarioOptions& o,
                                      const GaussNominalInertia& nominal, bool keep_rows, double end_time) {
  ContactCaseResult res;
  res.controller = which;
  res.model_error = err;
  const GaussCaseModels models = gauss_case_models(err, o.panda.relative_error);
  SpatialKinematics<double, 7> kin;
  const Vec3<double> start = rest_tool_position(models, o);
  const double table_z = start(2) - o.gap;
  Plant plant = contact_plant(models, o, table_contact(o, table_z, o.table_stiffness, o.table_damping,
                                                       o.friction_coefficient), res.stated_apparent_mass_kg);
  res.substeps = plant.config().substeps;
  res.min_apparent_mass_kg = INFINITY;
  long cycle = 0;
  // The impedance reference's depth: K_d (z_d - z) = -F_d and F_d = k (z_table - z).
  const double press_z = table_z - o.desired_force / o.table_stiffness - o.desired_force / o.impedance_stiffness;
  const double score_from = o.slide_start + o.circle_ramp;
  if (!(end_time > 0.0)) end_time = o.end_time();
  const double omega = 2.0 * kPi / o.circle_period;

  const bool force_along_z = is_implicit_force(which);
  auto refer = [&](double t, TaskReference<double, 3>& r) {
    // Along the normal: the impedance laws' reference sinks to press_z; the
    // implicit force's is at rest (its x-dot_d, x-ddot_d of (24) are zero: F_eid leads).
    if (force_along_z) {
      r.position(2) = press_z;
      r.velocity(2) = r.acceleration(2) = 0.0;
    } else {
      min_jerk(t, o.hold_time, o.approach_time, start(2), press_z, r.position(2), r.velocity(2), r.acceleration(2));
    }
    double th, thd, thdd;
    ramped_phase(t, omega, o.slide_start, o.circle_ramp, th, thd, thdd);
    // The circle starts at the tool's start point and leaves it along +y:
    // p = p0 + R (cos th - 1, sin th).
    const double c = std::cos(th), s = std::sin(th), rad = o.circle_radius;
    r.position.head<2>() = start.head<2>() + rad * Vec<double, 2>(c - 1.0, s);
    r.velocity.head<2>() = rad * thd * Vec<double, 2>(-s, c);
    r.acceleration.head<2>() = rad * (thd * thd * Vec<double, 2>(-c, -s) + thdd * Vec<double, 2>(-s, c));
  };

  double sum_f2 = 0.0, sum_p2 = 0.0, settle_sum = 0.0;
  long scored = 0, settle_n = 0;
  bool hybrid = false;
  const long steps = static_cast<long>(std::llround(end_time / o.panda.period));
  if (keep_rows) res.rows.reserve(static_cast<std::size_t>(steps) + 1);
  auto each = [&](const Vec<double, 7>& tau, auto& controller, const auto& task) {
    const double t = plant.time();
    const StepStatus status = task.last_status();
    if (is_fault(status)) res.faulted = true;
    if (status == StepStatus::torque_saturated) ++res.saturated_steps;
    forward_kinematics(models.plant, plant.q(), kin);  // the plant's model: its contact from these
    const auto contact = plant.contact_state(kin, plant.qd());
    const double fn = contact.force.normal_force;
    const Vec3<double> x = contact.point.position;
    TaskReference<double, 3> r;
    refer(t, r);
    const double measured = base_normal_force(kin.tool_rotation, task.last_sample().wrench);
    if (fn > 0.0 && res.first_contact_s < 0.0) res.first_contact_s = t;
    if (cycle++ % 10 == 0)
      for (int i = 0; i < 3; ++i)
        res.min_apparent_mass_kg = std::min(res.min_apparent_mass_kg, plant.apparent_mass(plant.q(), Vec3<double>::Unit(i)));
    res.max_normal_force_n = std::max(res.max_normal_force_n, std::isfinite(fn) ? fn : INFINITY);
    if (fn > o.force_alarm || !std::isfinite(fn)) res.force_alarm = true;
    if (t < o.slide_start - 0.5 * o.panda.period) res.impact_peak_n = std::max(res.impact_peak_n, fn);
    if (t >= o.slide_start - 0.2 && t < o.slide_start - 0.5 * o.panda.period) {
      settle_sum += fn - o.desired_force;
      ++settle_n;
    }
    const double plane_error = (x.head<2>() - r.position.head<2>()).norm();
    if (t >= score_from - 0.5 * o.panda.period) {
      const double fe = fn - o.desired_force;
      sum_f2 += fe * fe;
      sum_p2 += plane_error * plane_error;
      ++scored;
      res.max_force_error_n = std::max(res.max_force_error_n, std::abs(fe));
      res.max_plane_error_m = std::max(res.max_plane_error_m, plane_error);
      if (!(fn > 0.0)) ++res.lost_contact_steps;
    }
    // The sequencer (gauss_hybrid): hybrid once the sensor reads the switch force.
    if constexpr (std::is_same_v<std::decay_t<decltype(controller)>, PandaGauss>) {
      if (which == ContactController::gauss_hybrid && !hybrid &&
          base_normal_force(controller.context().kin.tool_rotation, task.last_sample().wrench) > o.switch_force) {
        hybrid = true;
        res.switch_time_s = t;
        TaskInteractions<double, ToolPositionTask> ia;
        std::get<0>(ia) = hybrid_interaction(o);
        controller.set_interaction(ia);
      }
    }
    if (keep_rows) {
      std::vector<double> row;
      row.reserve(43);
      row.push_back(t);
      for (int i = 0; i < 7; ++i) row.push_back(plant.q()(i));
      for (int i = 0; i < 7; ++i) row.push_back(plant.qd()(i));
      for (int i = 0; i < 7; ++i) row.push_back(tau(i));
      for (int i = 0; i < 3; ++i) row.push_back(x(i));
      for (int i = 0; i < 3; ++i) row.push_back(r.position(i));
      row.push_back(plane_error);
      row.push_back(fn);
      row.push_back(contact.force.tangential.norm());
      row.push_back(measured);
      row.push_back(o.desired_force);
      row.push_back(contact.force.sliding ? 1.0 : 0.0);
      row.push_back(hybrid ? 1.0 : 0.0);
      res.rows.push_back(std::move(row));
    }
  };
  InProcessRunStats stats;
  with_controller(which, models, o, nominal,
                  [&](auto& controller) { stats = run_contact_loop(controller, plant, o, end_time, refer, each); });
  res.safe_stop = stats.safe_stop;
  res.stop_reason = stats.stop_reason;
  res.rms_force_error_n = scored > 0 ? std::sqrt(sum_f2 / static_cast<double>(scored)) : 0.0;
  res.rms_plane_error_m = scored > 0 ? std::sqrt(sum_p2 / static_cast<double>(scored)) : 0.0;
  res.settle_force_error_n = settle_n > 0 ? settle_sum / static_cast<double>(settle_n) : 0.0;
  return res;
}

FidelityResult run_impedance_fidelity(ContactController which, GaussModelError err, const ContactScenarioOptions& o,
                                      const FidelityOptions& f, const GaussNominalInertia& nominal) {
  FidelityResult res;
  res.controller = which;
  res.model_error = err;
  const GaussCaseModels models = gauss_case_models(err, o.panda.relative_error);
  const Vec3<double> start = rest_tool_position(models, o);
  double stated_mass = 0.0;
  // The wall touches the tool at the start (depth 0), frictionless.
  Plant plant = contact_plant(models, o, table_contact(o, start(2), f.wall_stiffness, f.wall_damping, 0.0), stated_mass);
  const double end_time = f.window_end();
  auto refer = [&](double t, TaskReference<double, 3>& r) {
    r.position = start;
    r.velocity.setZero();
    r.acceleration.setZero();
    min_jerk(t, 0.0, f.ramp_time, start(2), start(2) - f.preload_depth, r.position(2), r.velocity(2),
             r.acceleration(2));
    if (t > f.ramp_time) {
      for (int i = 0; i < 3; ++i) {
        const double w = 2.0 * kPi * f.frequency[i], a = f.amplitude[i], s = w * (t - f.ramp_time);
        r.position(2) -= a * std::sin(s);
        r.velocity(2) -= a * w * std::cos(s);
        r.acceleration(2) += a * w * w * std::sin(s);
      }
    }
  };
  // Per cycle: z_d - z, z-dot_d - z-dot, z-ddot_d, z-dot and F_e,z (true) on the window.
  std::vector<double> e, ed, add, zd, fe;
  const double from = f.window_start();
  auto each = [&](const Vec<double, 7>&, auto&, const auto& task) {
    const double t = plant.time();
    if (is_fault(task.last_status())) res.faulted = true;
    if (t < from - 0.5 * o.panda.period) return;
    const auto c = plant.contact();
    TaskReference<double, 3> r;
    refer(t, r);
    const double z_dot = (c.point.jacobian * plant.qd())(2);
    e.push_back(r.position(2) - c.point.position(2));
    ed.push_back(r.velocity(2) - z_dot);
    add.push_back(r.acceleration(2));
    zd.push_back(z_dot);
    fe.push_back(-c.force.normal_force);
  };
  InProcessRunStats stats;
  with_controller(which, models, o, nominal,
                  [&](auto& controller) { stats = run_contact_loop(controller, plant, o, end_time, refer, each); });
  res.safe_stop = stats.safe_stop;
  // (19) along the normal, one row per interior sample, z-ddot by central differences.
  const int n = static_cast<int>(fe.size()) - 2;
  if (n < 3) return res;
  Eigen::MatrixXd a(n, 3);
  Eigen::VectorXd b(n);
  for (int k = 0; k < n; ++k) {
    const double zdd = (zd[k + 2] - zd[k]) / (2.0 * o.panda.period);
    a(k, 0) = add[k + 1] - zdd;
    a(k, 1) = ed[k + 1];
    a(k, 2) = e[k + 1];
    b(k) = fe[k + 1];
  }
  const Eigen::Vector3d p = a.colPivHouseholderQr().solve(b);
  res.inertia = p(0);
  res.damping = p(1);
  res.stiffness = p(2);
  res.fit_rms_n = std::sqrt((a * p - b).squaredNorm() / n);
  res.force_rms_n = std::sqrt(b.squaredNorm() / n);
  res.mean_force_n = -b.mean();
  double e2 = 0.0;
  for (int k = 0; k < n; ++k) e2 += a(k, 2) * a(k, 2);
  res.rms_position_error_m = std::sqrt(e2 / n);
  return res;
}

void print_contact_table(std::FILE* out, const std::vector<ContactCaseResult>& rows,
                         const std::vector<FidelityResult>& fidelity, const ContactScenarioOptions& o) {
  std::fprintf(out,
               "\nPress and slide (Panda, table k = %.0f N/m, mu = %.2f; F_d = %.0f N; circle r = %.2f m, %.0f s): "
               "true contact force\n%-31s %-18s %8s %9s %10s %10s %10s %11s %11s %6s %6s  %s\n",
               o.table_stiffness, o.friction_coefficient, o.desired_force, o.circle_radius, o.circle_period,
               "controller", "model_error", "touch[s]", "impact[N]", "settle[N]", "RMS F[N]", "max F[N]",
               "RMS xy[m]", "max xy[m]", "lost", "sat.", "flags");
  for (const auto& r : rows)
    std::fprintf(out, "%-31s %-18s %8.3f %9.2f %10.3f %10.3f %10.3f %11.3e %11.3e %6ld %6ld  %s%s%s\n",
                 to_string(r.controller), to_string(r.model_error), r.first_contact_s, r.impact_peak_n,
                 r.settle_force_error_n, r.rms_force_error_n, r.max_force_error_n, r.rms_plane_error_m,
                 r.max_plane_error_m, r.lost_contact_steps, r.saturated_steps, r.force_alarm ? "FORCE>alarm " : "",
                 r.faulted ? "FAULT " : "", r.safe_stop ? "SAFE-STOP" : "");
  std::fprintf(out, "\nImpedance fidelity along the wall's normal (target Lambda = %.2f kg, B = %.1f N s/m, K = %.0f N/m)\n"
               "%-31s %-18s %10s %10s %10s %10s %10s %12s\n",
               o.impedance_mass, o.impedance_damping(), o.impedance_stiffness, "controller", "model_error", "Lambda",
               "B", "K", "fit[N]", "mean F[N]", "RMS z_d-z[m]");
  for (const auto& r : fidelity)
    std::fprintf(out, "%-31s %-18s %10.3f %10.2f %10.1f %10.3f %10.2f %12.3e%s\n", to_string(r.controller),
                 to_string(r.model_error), r.inertia, r.damping, r.stiffness, r.fit_rms_n, r.mean_force_n,
                 r.rms_position_error_m,
                 (r.faulted || r.safe_stop) ? "  FAULT" : "");
}

nlohmann::ordered_json contact_json(const std::vector<ContactCaseResult>& rows,
                                    const std::vector<FidelityResult>& fidelity, const ContactScenarioOptions& o,
                                    const FidelityOptions& fo) {
  using Json = nlohmann::ordered_json;
  auto num = [](double v) { return std::isfinite(v) ? v : -1.0; };
  const Json impedance = {{"mass", o.impedance_mass}, {"damping", o.impedance_damping()}, {"stiffness", o.impedance_stiffness}};
  const Json press_scenario = {{"robot", "Franka Panda"},
                               {"control_hz", 1.0 / o.panda.period},
                               {"tool_point", "flange origin"},
                               {"gap_m", o.gap},
                               {"table_stiffness", o.table_stiffness},
                               {"table_damping", o.table_damping},
                               {"friction_coefficient", o.friction_coefficient},
                               {"tangential_stiffness", o.tangential_stiffness},
                               {"sensor_noise_force_n", o.sensor_noise_force},
                               {"sensor_cutoff_hz", o.sensor_cutoff},
                               {"desired_force_n", o.desired_force},
                               {"impedance", impedance},
                               {"switch_force_n", o.switch_force},
                               {"approach", {o.hold_time, o.hold_time + o.approach_time}},
                               {"slide_start_s", o.slide_start},
                               {"circle_radius_m", o.circle_radius},
                               {"circle_period_s", o.circle_period},
                               {"circle_ramp_s", o.circle_ramp},
                               {"scored_circles", o.scored_circles},
                               {"force_alarm_n", o.force_alarm}};
  Json press_rows = Json::array();
  for (const auto& r : rows)
    press_rows.push_back({{"controller", to_string(r.controller)},
                          {"model_error", to_string(r.model_error)},
                          {"first_contact_s", r.first_contact_s},
                          {"impact_peak_n", num(r.impact_peak_n)},
                          {"settle_force_error_n", num(r.settle_force_error_n)},
                          {"rms_force_error_n", num(r.rms_force_error_n)},
                          {"max_force_error_n", num(r.max_force_error_n)},
                          {"rms_plane_error_m", num(r.rms_plane_error_m)},
                          {"max_plane_error_m", num(r.max_plane_error_m)},
                          {"max_normal_force_n", num(r.max_normal_force_n)},
                          {"lost_contact_steps", r.lost_contact_steps},
                          {"saturated_steps", r.saturated_steps},
                          {"switch_time_s", r.switch_time_s},
                          {"substeps", r.substeps},
                          {"stated_apparent_mass_kg", r.stated_apparent_mass_kg},
                          {"min_apparent_mass_kg", num(r.min_apparent_mass_kg)},
                          {"force_alarm", r.force_alarm},
                          {"faulted", r.faulted},
                          {"safe_stop", r.safe_stop}});
  const Json fidelity_scenario = {
      {"wall_stiffness", fo.wall_stiffness},
      {"wall_damping", fo.wall_damping},
      {"preload_depth_m", fo.preload_depth},
      {"window_s", {fo.window_start(), fo.window_end()}},
      {"amplitude_m", {fo.amplitude[0], fo.amplitude[1], fo.amplitude[2]}},
      {"frequency_hz", {fo.frequency[0], fo.frequency[1], fo.frequency[2]}},
      {"fit", "least squares of (19) along the normal, z-ddot by central differences, true contact force"}};
  Json fidelity_rows = Json::array();
  for (const auto& r : fidelity)
    fidelity_rows.push_back({{"controller", to_string(r.controller)},
                             {"model_error", to_string(r.model_error)},
                             {"inertia", num(r.inertia)},
                             {"damping", num(r.damping)},
                             {"stiffness", num(r.stiffness)},
                             {"fit_rms_n", num(r.fit_rms_n)},
                             {"force_rms_n", num(r.force_rms_n)},
                             {"mean_force_n", num(r.mean_force_n)},
                             {"rms_position_error_m", num(r.rms_position_error_m)},
                             {"faulted", r.faulted || r.safe_stop}});
  return {{"press_and_slide", {{"scenario", press_scenario}, {"rows", std::move(press_rows)}}},
          {"impedance_fidelity",
           {{"scenario", fidelity_scenario},
            {"target", {{"inertia", o.impedance_mass}, {"damping", o.impedance_damping()}, {"stiffness", o.impedance_stiffness}}},
            {"rows", std::move(fidelity_rows)}}}};
}

bool write_contact_case_csv(const std::string& path, const ContactCaseResult& r) {
  return write_rows_csv(path, ContactCaseResult::columns(), r.rows, 9);
}

}  // namespace osftde::sim
