#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/csv.hpp"
#include "osftde/sim/gauss_loop_parts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/hal/canopen/master.hpp"
#include "osftde/sim/in_process_loop.hpp"
#include "osftde/sim/joint_map_bus.hpp"
#include "osftde/sim/nominal_inertia_design.hpp"
#include "osftde/sim/panda_model_error.hpp"
#include "osftde/sim/planar_plant.hpp"
#include "osftde/sim/printf_text.hpp"

namespace osftde::sim {

namespace {
using Panda = SpatialChain<double, 7>;
using Gauss = GaussController<Panda, ToolPositionTask>;
using Osftde = OsftdeController<Panda, ToolPositionTask>;
using Refs = std::tuple<TaskReference<double, 3>>;

// The paper's Table I (Sarcos Master Arm, real robot): RMS error [m].
struct PaperRow {
  GaussScenarioController controller;
  double slow, fast;
};
constexpr PaperRow kPaperTable1[] = {{GaussScenarioController::gauss_m2, 0.0122, 0.0130},
                                     {GaussScenarioController::gauss_m1, 0.0126, 0.0136},
                                     {GaussScenarioController::gauss_identity, 0.0130, 0.0140}};

// Control 1 kHz, supervision 100 Hz, telemetry 10 Hz.
constexpr hal::StaticSchedule<3> kGaussSchedule{
    1'000'000, 100, {{{"control", 1, 600'000}, {"supervision", 10, 100'000}, {"telemetry", 100, 200'000}}}};
static_assert(kGaussSchedule.valid(), "the figure-eight scenario's schedule must fit its tick");

NullSpacePosture<double, 7> posture(const GaussScenarioOptions& o) {
  NullSpacePosture<double, 7> p;
  p.enabled = true;
  p.rest = o.rest_posture;
  p.kp.setConstant(o.kp0);
  p.kv.setConstant(o.kd0);
  return p;
}

PositionGains<double, 3> task_gains(const GaussScenarioOptions& o) {
  PositionGains<double, 3> g;
  g.kp.setConstant(o.kp);
  g.kv.setConstant(o.kd);
  return g;
}

// Quintic ramp r(s) = 10 s^3 - 15 s^4 + 6 s^5 of the phase rate, its integral
// and derivative, s in [0, 1].
void quintic_ramp(double s, double& r, double& r_integral, double& r_dot) {
  s = std::clamp(s, 0.0, 1.0);
  const double s2 = s * s, s3 = s2 * s;
  r = s3 * (10.0 - 15.0 * s + 6.0 * s2);
  r_integral = s2 * s2 * (2.5 - 3.0 * s + s2);
  r_dot = 30.0 * s2 * (1.0 - 2.0 * s + s2);
}

// The figure eight's references and its measurements, for the in-process runs
// (measured on the plant's true state) and the runs over a bus (on the
// measured joint state): one copy of the path and of Table I's metrics.
struct FigureEightProbe {
  FigureEightProbe(const FigureEight& e, const GaussCaseModels& m, const GaussScenarioOptions& opts, double score,
                   const GaussNominalInertia* nominal)
      : eight(e),
        models(m),
        o(opts),
        score_from(score),
        nominal_inertia(nominal ? &nominal->nominal_inertia : nullptr),
        schedule(nominal ? nominal->schedule : nullptr) {}

  const Refs& references(double t) {
    auto& r = std::get<0>(refs);
    eight.sample(t, r.position, r.velocity, r.acceleration);
    return refs;
  }

  // One cycle at scenario time t: the tool error (scored from score_from on)
  // and the CSV row.
  void record(double t, const Vec<double, 7>& q, const Vec<double, 7>& qd, const Vec<double, 7>& tau, StepStatus status,
              bool keep_rows, GaussCaseResult& res) {
    if (is_fault(status)) res.faulted = true;
    if (status == StepStatus::torque_saturated) ++res.saturated_steps;
    Vec<double, 3> xd, xdd_unused, xddd_unused;
    eight.sample(t, xd, xdd_unused, xddd_unused);
    forward_kinematics(models.plant, q, kin);
    const Vec<double, 3> x = kin.tool_position;
    const double err = (x - xd).norm();
    // The scheduled controller's A_bar at q (its rule: the cell kept within the hysteresis).
    if (schedule && (cell < 0 || !schedule_cell_holds<double, 7>(*schedule, cell, q))) {
      cell = schedule_cell<double, 7>(*schedule, q);
      scheduled_a_bar = schedule_matrix<double, 7>(schedule->nominal_inertia, cell);
    }
    if (t >= score_from - 0.5 * o.period) {
      sum_squared += err * err;
      ++scored;
      res.max_error_m = std::max(res.max_error_m, std::isfinite(err) ? err : INFINITY);
      if (schedule) {
        res.max_tde_energy_norm =
            std::max(res.max_tde_energy_norm, tde_energy_norm<double, 7>(mass_matrix(models.plant, kin), scheduled_a_bar));
      } else if (nominal_inertia) {
        res.max_tde_energy_norm =
            std::max(res.max_tde_energy_norm, tde_energy_norm<double, 7>(mass_matrix(models.plant, kin), *nominal_inertia));
      }
    }
    if (keep_rows) {
      std::vector<double> row;
      row.reserve(29);
      row.push_back(t);
      for (int i = 0; i < 7; ++i) row.push_back(q(i));
      for (int i = 0; i < 7; ++i) row.push_back(qd(i));
      for (int i = 0; i < 7; ++i) row.push_back(tau(i));
      for (int i = 0; i < 3; ++i) row.push_back(x(i));
      for (int i = 0; i < 3; ++i) row.push_back(xd(i));
      row.push_back(err);
      res.rows.push_back(std::move(row));
    }
  }

  void finish(GaussCaseResult& res) const {
    res.rms_error_m = scored > 0 ? std::sqrt(sum_squared / static_cast<double>(scored)) : 0.0;
    if (!std::isfinite(res.rms_error_m)) res.rms_error_m = INFINITY;
  }

  const FigureEight& eight;
  const GaussCaseModels& models;
  const GaussScenarioOptions& o;
  double score_from;
  const Mat<double, 7, 7>* nominal_inertia;
  const NominalInertiaSchedule<7>* schedule;
  int cell = -1;
  Mat<double, 7, 7> scheduled_a_bar = Mat<double, 7, 7>::Zero();
  Refs refs;
  SpatialKinematics<double, 7> kin;
  double sum_squared = 0.0;
  long scored = 0;
};

}  // namespace

// The scenario's pieces (gauss_loop_parts.hpp).
SpatialPlant<double, 7> gauss_plant(const GaussCaseModels& models, const GaussScenarioOptions& o) {
  SpatialPlant<double, 7>::Config pc;
  pc.model = models.plant;
  pc.period = o.period;
  pc.substeps = o.substeps;
  SpatialPlant<double, 7> plant(pc);
  plant.reset(o.rest_posture);
  return plant;
}

// The path through the tool position at the rest posture.
FigureEight gauss_figure_eight(const GaussCaseModels& models, const GaussScenarioOptions& o, double cycle_time) {
  SpatialKinematics<double, 7> kin;
  forward_kinematics(models.plant, o.rest_posture, kin);
  FigureEight eight;
  eight.centre = kin.tool_position;
  eight.height = o.height;
  eight.width = o.width;
  eight.omega = 2.0 * kPi / cycle_time;
  eight.settle = o.settle_time;
  eight.ramp = o.ramp_time;
  return eight;
}

PandaOsftde gauss_osftde(const GaussCaseModels& models, const GaussScenarioOptions& o, const GaussNominalInertia& nominal) {
  Osftde::Config c;
  c.kinematics = models.controller;
  c.nominal_inertia_inverse = nominal.nominal_inertia_inverse;
  c.period = o.period;
  std::get<0>(c.gains) = task_gains(o);
  c.torque_limit = o.torque_limit;
  c.posture = posture(o);
  c.schedule = nominal.schedule;
  return Osftde(c);
}

PandaGauss::Config gauss_controller_config(const GaussCaseModels& models, const GaussScenarioOptions& o,
                                           GaussMetric metric) {
  PandaGauss::Config c;
  c.model = models.controller;
  c.metric = metric;
  std::get<0>(c.gains) = task_gains(o);
  c.posture = posture(o);
  c.torque_limit = o.torque_limit;
  return c;
}

hal::SafetyEnvelope<double, 7> gauss_envelope(const GaussScenarioOptions& o) {
  hal::SafetyEnvelope<double, 7> e;
  e.limit = o.torque_limit;
  e.rate_limit = o.torque_rate_limit;
  e.position_min = o.joint_min;
  e.position_max = o.joint_max;
  e.velocity_limit = o.joint_velocity_limit;
  e.position_margin = o.joint_margin;
  return e;
}

namespace {

template <typename Controller>
void run_through_loop(Controller& controller, const GaussCaseModels& models, const GaussScenarioOptions& o,
                      const FigureEight& eight, double end_time, double score_from,
                      const GaussNominalInertia* nominal, bool keep_rows, GaussCaseResult& res) {
  SpatialPlant<double, 7> plant = gauss_plant(models, o);

  const long steps = static_cast<long>(std::llround(end_time / o.period));
  if (keep_rows) res.rows.reserve(static_cast<std::size_t>(steps) + 1);
  FigureEightProbe probe(eight, models, o, score_from, nominal);
  auto references_at = [&](hal::TimeNs stamp) -> const Refs& { return probe.references(static_cast<double>(stamp) * 1e-9); };
  auto after_cycle = [&](const Vec<double, 7>& tau, const auto& task) {
    probe.record(plant.time(), plant.q(), plant.qd(), tau, task.last_status(), keep_rows, res);
  };
  ScenarioClock clock(/*realtime=*/false);
  const InProcessRunStats stats = run_in_process_loop(clock, plant, controller, gauss_envelope(o), kGaussSchedule,
                                                      static_cast<std::uint64_t>(steps) + 1, references_at, after_cycle);
  probe.finish(res);
  res.safe_stop = stats.safe_stop;
}

// The OSFTDE case over any bus, measured from the samples (see the header).
template <typename Bus>
FigureEightBusResult run_osftde_on_bus(Bus& bus, GaussModelError err, double cycle_time, double end_time,
                                       const GaussScenarioOptions& o, const GaussNominalInertia& nominal,
                                       bool keep_rows, bool realtime, const BusCaseOptions& b) {
  FigureEightBusResult out;
  GaussCaseResult& res = out.eight;
  res.controller = GaussScenarioController::osftde;
  res.model_error = err;
  res.cycle_time = cycle_time;
  const GaussCaseModels models = gauss_case_models(err, o.relative_error);
  const FigureEight eight = gauss_figure_eight(models, o, cycle_time);
  const double score_from = o.settle_time + o.ramp_time;
  if (!(end_time > 0.0)) end_time = score_from + o.scored_cycles * cycle_time;
  Osftde controller = gauss_osftde(models, o, nominal);
  FigureEightProbe probe(eight, models, o, score_from, &nominal);

  const std::uint64_t steps = static_cast<std::uint64_t>(std::llround(end_time / o.period));
  if (keep_rows) res.rows.reserve(static_cast<std::size_t>(steps) + 1);
  auto references = [&](double t) -> const Refs& { return probe.references(t); };
  auto record = [&](double t, const Vec<double, 7>& q, const Vec<double, 7>& qd, const Vec<double, 7>& tau,
                    StepStatus status) { probe.record(t, q, qd, tau, status, keep_rows, res); };
  const hal::StaticSchedule<3> schedule = scenario_schedule(static_cast<hal::TimeNs>(std::llround(o.period * 1e9)));
  out.loop = run_case_on_bus(bus, controller, gauss_envelope(o), schedule, steps, realtime, b, references, record,
                             out.running_cycles);
  probe.finish(res);
  res.safe_stop = out.loop.stop_reason != hal::SafeStopReason::none && out.loop.stop_reason != hal::SafeStopReason::requested;
  return out;
}
}  // namespace

const char* to_string(GaussScenarioController c) {
  switch (c) {
    case GaussScenarioController::gauss_m2: return "gauss_m2";
    case GaussScenarioController::gauss_m1: return "gauss_m1";
    case GaussScenarioController::gauss_identity: return "gauss_identity";
    case GaussScenarioController::osftde: return "osftde";
  }
  return "unknown";
}

const char* to_string(GaussModelError e) {
  switch (e) {
    case GaussModelError::none: return "none";
    case GaussModelError::alternating_10pct: return "alternating_10pct";
  }
  return "unknown";
}

std::vector<std::string> GaussCaseResult::columns() {
  std::vector<std::string> c{"t"};
  for (const char* p : {"q", "qd", "tau"})
    for (int i = 0; i < 7; ++i) c.push_back(std::string(p) + std::to_string(i));
  for (const char* p : {"x", "y", "z", "x_d", "y_d", "z_d", "error_m"}) c.push_back(p);
  return c;
}

void ramped_phase(double t, double omega, double settle, double ramp, double& theta, double& theta_d,
                  double& theta_dd) {
  // theta' = omega r((t - settle) / ramp), so theta = omega ramp R(s) during the
  // ramp and omega (t - settle - ramp / 2) after it.
  const double tau = t - settle;
  theta = 0.0;
  theta_d = 0.0;
  theta_dd = 0.0;
  if (tau > 0.0) {
    double r, r_integral, r_dot;
    quintic_ramp(tau / ramp, r, r_integral, r_dot);
    if (tau < ramp) {
      theta = omega * ramp * r_integral;
      theta_d = omega * r;
      theta_dd = omega * r_dot / ramp;
    } else {
      theta = omega * (tau - 0.5 * ramp);
      theta_d = omega;
    }
  }
}

void FigureEight::sample(double t, Vec<double, 3>& x, Vec<double, 3>& xd, Vec<double, 3>& xdd) const {
  double theta, theta_d, theta_dd;
  ramped_phase(t, omega, settle, ramp, theta, theta_d, theta_dd);
  const double s = std::sin(theta), c = std::cos(theta);
  const double s2 = std::sin(2.0 * theta), c2 = std::cos(2.0 * theta);
  // z = h sin(theta), y = (w / 2) sin(2 theta)
  const double z = height * s, dz = height * c, ddz = -height * s;
  const double y = 0.5 * width * s2, dy = width * c2, ddy = -2.0 * width * s2;
  x = centre + Vec<double, 3>(0.0, y, z);
  xd = Vec<double, 3>(0.0, dy * theta_d, dz * theta_d);
  xdd = Vec<double, 3>(0.0, ddy * theta_d * theta_d + dy * theta_dd, ddz * theta_d * theta_d + dz * theta_dd);
}

GaussCaseModels gauss_case_models(GaussModelError e, double relative_error) {
  GaussCaseModels m{models::panda<double>(), models::panda<double>()};
  // Masses and inertias of the controller's model off by +/- r, alternating
  // link by link (sim/panda_model_error.hpp, shared with the A_bar tool).
  if (e == GaussModelError::alternating_10pct) m.controller = panda_alternating_model<double>(relative_error);
  return m;
}

GaussCaseResult run_gauss_case(GaussScenarioController which, GaussModelError err, double cycle_time,
                               const GaussScenarioOptions& o, const GaussNominalInertia& nominal, bool keep_rows) {
  const GaussCaseModels models = gauss_case_models(err, o.relative_error);
  GaussCaseResult res;
  res.controller = which;
  res.model_error = err;
  res.cycle_time = cycle_time;
  const FigureEight eight = gauss_figure_eight(models, o, cycle_time);
  const double score_from = o.settle_time + o.ramp_time;
  const double end_time = score_from + o.scored_cycles * cycle_time;
  if (which == GaussScenarioController::osftde) {
    Osftde controller = gauss_osftde(models, o, nominal);
    run_through_loop(controller, models, o, eight, end_time, score_from, &nominal, keep_rows, res);
  } else {
    Gauss controller(gauss_controller_config(
        models, o,
        which == GaussScenarioController::gauss_m2   ? GaussMetric::inverse_inertia_squared
        : which == GaussScenarioController::gauss_m1 ? GaussMetric::inverse_inertia
                                                     : GaussMetric::identity));
    run_through_loop(controller, models, o, eight, end_time, score_from, nullptr, keep_rows, res);
  }
  return res;
}

std::vector<GaussTableRow> run_gauss_table1(const GaussScenarioOptions& o, const std::vector<GaussNominalInertia>& nominal,
                                            bool keep_rows) {
  std::vector<GaussTableRow> rows;
  for (GaussModelError e : {GaussModelError::none, GaussModelError::alternating_10pct}) {
    for (GaussScenarioController c : {GaussScenarioController::gauss_m2, GaussScenarioController::gauss_m1,
                                      GaussScenarioController::gauss_identity, GaussScenarioController::osftde}) {
      const GaussNominalInertia& n = nominal[e == GaussModelError::none ? 0 : 1];
      GaussTableRow row{c, e, run_gauss_case(c, e, 8.0, o, n, keep_rows), run_gauss_case(c, e, 4.0, o, n, keep_rows)};
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

void print_gauss_table1(std::FILE* f, const std::vector<GaussTableRow>& rows) {
  std::fprintf(f, "\nGauss-principle paper, Table I: RMS tool-position error [m] on the figure eight\n");
  std::fprintf(f, "%-15s %-18s %12s %12s %11s %11s %8s   %s\n", "controller", "model_error", "slow (8 s)",
               "fast (4 s)", "max slow", "max fast", "sat.", "paper (Sarcos arm) slow / fast");
  for (const auto& r : rows) {
    char paper[64] = "-";
    for (const auto& p : kPaperTable1)
      if (p.controller == r.controller) std::snprintf(paper, sizeof paper, "%.4f / %.4f", p.slow, p.fast);
    std::fprintf(f, "%-15s %-18s %12.3e %12.3e %11.3e %11.3e %8ld   %s%s\n", to_string(r.controller),
                 to_string(r.model_error), r.slow.rms_error_m, r.fast.rms_error_m, r.slow.max_error_m,
                 r.fast.max_error_m, r.slow.saturated_steps + r.fast.saturated_steps, paper,
                 (r.slow.faulted || r.fast.faulted || r.slow.safe_stop || r.fast.safe_stop) ? "  FAULT" : "");
  }
}

nlohmann::ordered_json gauss_table1_json(const std::vector<GaussTableRow>& rows, const GaussScenarioOptions& o,
                                         const std::vector<GaussNominalInertia>& nominal) {
  using Json = nlohmann::ordered_json;
  const Json scenario = {
      {"robot", "Franka Panda (Gaz et al. 2019 parameters)"},
      {"control_hz", 1.0 / o.period},
      {"plant", printf_text("RK4, %d sub-steps per period", o.substeps)},
      {"figure_eight", printf_text("y-z plane through the tool at the rest posture, z = z0 + %.3f sin(theta), "
                            "y = y0 + %.3f sin(theta) cos(theta)",
                            o.height, o.width)},
      {"cycles_s", {8, 4}},
      {"score_from_s", o.settle_time + o.ramp_time},
      {"scored_cycles", o.scored_cycles},
      {"kp", o.kp},
      {"kd", o.kd},
      {"kp0", o.kp0},
      {"kd0", o.kd0},
      {"model_error", printf_text("alternating_10pct: controller's link masses and inertias x(1 +/- %.2f), "
                           "alternating link by link",
                           o.relative_error)}};
  Json nominal_json = Json::array();
  for (std::size_t i = 0; i < nominal.size(); ++i)
    nominal_json.push_back({{"model_error", i == 0 ? "none" : "alternating_10pct"},
                            {"scale", nominal[i].scale},
                            {"worst_energy_norm", nominal[i].worst_energy_norm},
                            {"admissible", nominal[i].admissible}});
  Json paper = Json::array();
  for (const auto& p : kPaperTable1)
    paper.push_back({{"controller", to_string(p.controller)}, {"rms_error_slow_m", p.slow}, {"rms_error_fast_m", p.fast}});
  Json ours = Json::array();
  auto num = [](double v) { return std::isfinite(v) ? v : -1.0; };
  for (const auto& r : rows)
    ours.push_back({{"controller", to_string(r.controller)},
                    {"model_error", to_string(r.model_error)},
                    {"rms_error_slow_m", num(r.slow.rms_error_m)},
                    {"rms_error_fast_m", num(r.fast.rms_error_m)},
                    {"max_error_slow_m", num(r.slow.max_error_m)},
                    {"max_error_fast_m", num(r.fast.max_error_m)},
                    {"saturated_steps", r.slow.saturated_steps + r.fast.saturated_steps},
                    {"max_tde_energy_norm", std::max(r.slow.max_tde_energy_norm, r.fast.max_tde_energy_norm)},
                    {"faulted", r.slow.faulted || r.fast.faulted || r.slow.safe_stop || r.fast.safe_stop}});
  return {{"scenario", scenario},
          {"osftde_nominal_inertia", std::move(nominal_json)},
          {"paper_table1", std::move(paper)},
          {"rows", std::move(ours)}};
}

bool write_gauss_case_csv(const std::string& path, const GaussCaseResult& r) {
  return write_rows_csv(path, GaussCaseResult::columns(), r.rows, 9);
}

FigureEightBusResult run_figure_eight_osftde_over_can(hal::canopen::CanOpenMaster& master, GaussModelError e,
                                                      double cycle_time, double end_time, const GaussScenarioOptions& o,
                                                      const GaussNominalInertia& nominal, bool keep_rows, bool realtime,
                                                      const BusCaseOptions& b) {
  hal::canopen::CanOpenBus<double, 7> bus(master);
  return run_osftde_on_bus(bus, e, cycle_time, end_time, o, nominal, keep_rows, realtime, b);
}

FigureEightBusResult run_figure_eight_osftde_joint_mapped(const hal::canopen::JointChannel* map, GaussModelError e,
                                                          double cycle_time, double end_time,
                                                          const GaussScenarioOptions& o,
                                                          const GaussNominalInertia& nominal, bool keep_rows,
                                                          int torque_delay) {
  const GaussCaseModels models = gauss_case_models(e, o.relative_error);
  SpatialPlant<double, 7> plant = gauss_plant(models, o);
  InProcessBus<double, 7, SpatialPlant<double, 7>> inner(plant);
  JointMapBus<InProcessBus<double, 7, SpatialPlant<double, 7>>> bus(inner, map, torque_delay);
  BusCaseOptions b;
  b.actuation_delay = torque_delay;  // as in run_paper_osftde_joint_mapped
  return run_osftde_on_bus(bus, e, cycle_time, end_time, o, nominal, keep_rows, /*realtime=*/false, b);
}

}  // namespace osftde::sim
