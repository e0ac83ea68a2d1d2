#include "osftde/sim/paper_scenario.hpp"

#include <algorithm>
#include <cmath>

#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"
#include "osftde/sim/in_process_loop.hpp"
#include "osftde/sim/joint_map_bus.hpp"
#include "osftde/sim/nominal_inertia_design.hpp"
#include "osftde/sim/planar_plant.hpp"

namespace osftde::sim {

namespace {
using Arm = PlanarChain<double, 3>;
using Tasks2 = std::tuple<EndEffectorPositionTask, EndEffectorOrientationTask>;
using Osftde = OsftdeController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
using Osf = OsfController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
using Pinv = PseudoInverseController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
using Refs = Osftde::References;
using Gains = Osftde::Gains;
constexpr double kRadToDeg = 180.0 / kPi;

Gains make_gains(const PaperScenarioOptions& o) {
  Gains g;
  std::get<0>(g).kp.setConstant(o.kp_position);
  std::get<0>(g).kv.setConstant(o.kv_position);
  std::get<1>(g).kp.setConstant(o.kp_orientation);
  std::get<1>(g).kv.setConstant(o.kv_orientation);
  return g;
}
}  // namespace

const char* to_string(PaperController c) {
  switch (c) {
    case PaperController::pseudo_inverse: return "pseudo_inverse";
    case PaperController::osf: return "osf";
    case PaperController::osftde: return "osftde";
  }
  return "?";
}

const char* to_string(PaperModelError e) {
  switch (e) {
    case PaperModelError::none: return "none";
    case PaperModelError::inertia_5pct: return "inertia_5pct";
    case PaperModelError::params_5pct: return "params_5pct";
    case PaperModelError::payload_5pct: return "payload_5pct";
  }
  return "?";
}

std::vector<std::string> PaperCaseResult::columns() {
  return {"t",   "q0",   "q1",   "q2",     "qd0", "qd1",   "qd2",        "tau0",
          "tau1", "tau2", "ee_x", "ee_y", "ee_dev", "phi", "phi_d", "phi_err_deg"};
}

void OrientationSwing::sample(double t, double& phi, double& phid, double& phidd) const {
  const double c = std::cos(omega * t), s = std::sin(omega * t);
  const double u = 0.5 * (1.0 - c);  // u' = w s / 2, u'' = w^2 c / 2
  phi = phi0 + amplitude * u * u;
  phid = amplitude * 2.0 * u * (0.5 * omega * s);
  phidd = amplitude * 2.0 * ((0.5 * omega * s) * (0.5 * omega * s) + u * (0.5 * omega * omega * c));
}

PaperCaseModels paper_case_models(PaperModelError e, double r) {
  const Arm exact = paper_3dof_arm<double>();
  const Arm alternating = scale_link_inertia(exact, {r, -r, r});
  const Arm heavier = scale_link_inertia(exact, {r, r, r});
  switch (e) {
    case PaperModelError::none: return {exact, exact, exact};
    case PaperModelError::inertia_5pct: return {exact, alternating, exact};
    case PaperModelError::params_5pct: return {exact, alternating, alternating};
    case PaperModelError::payload_5pct: return {heavier, exact, exact};
  }
  return {exact, exact, exact};
}

namespace {

// Control 1 kHz, supervision 100 Hz, telemetry 10 Hz; budgets checked at compile time.
constexpr hal::StaticSchedule<3> kPaperSchedule{
    1'000'000, 100, {{{"control", 1, 600'000}, {"supervision", 10, 100'000}, {"telemetry", 100, 200'000}}}};
static_assert(kPaperSchedule.valid(), "the paper scenario's schedule must fit its tick");

// The scenario's references and its measurements, for the in-process runs
// (measured on the plant's true state) and the runs over a bus (on the
// measured joint state): one copy of the swing and of Table I's metrics.
struct PaperProbe {
  PaperProbe(const PaperScenarioOptions& opts, const PaperCaseModels& m, const NominalInertia& nominal)
      : o(opts), models(m), nominal_inertia(nominal.inverse.llt().solve(Mat<double, 3, 3>::Identity())) {
    forward_kinematics(models.plant, o.initial_posture, kin);
    pose0 = end_effector_pose(kin);
    swing = {pose0(2), o.swing_amplitude_deg / kRadToDeg, 2.0 * kPi / o.swing_period};
    std::get<0>(refs).position = pose0.head<2>();
    phi_d = pose0(2);
  }

  // The task references at scenario time t: hold, then the swing.
  const Refs& references(double t) {
    const bool swinging = t >= o.settle_time - 0.5 * o.period;
    double phid_d, phidd_d;
    swing.sample(swinging ? t - o.settle_time : 0.0, phi_d, phid_d, phidd_d);
    std::get<1>(refs).position(0) = phi_d;
    std::get<1>(refs).velocity(0) = phid_d;
    std::get<1>(refs).acceleration(0) = phidd_d;
    return refs;
  }

  // Table I's metrics (scored after the hold) and the CSV row of one cycle.
  void record(double t, const Vec<double, 3>& q, const Vec<double, 3>& qd, const Vec<double, 3>& tau, bool keep_rows,
              PaperCaseResult& res) {
    forward_kinematics(models.plant, q, kin);
    const Vec<double, 3> pose = end_effector_pose(kin);
    const double dev = (pose.head<2>() - pose0.head<2>()).norm();
    const double phi_err = wrap_angle(phi_d - pose(2)) * kRadToDeg;
    if (t >= o.settle_time - 0.5 * o.period) {
      const Mat<double, 3, 3> a_true = mass_matrix(models.plant, kin);
      res.max_tde_energy_norm = std::max(res.max_tde_energy_norm, tde_energy_norm<double, 3>(a_true, nominal_inertia));
      res.max_tde_norm2 = std::max(res.max_tde_norm2, tde_norm2<double, 3>(a_true, nominal_inertia));
      res.max_ee_deviation_m = std::max(res.max_ee_deviation_m, dev);
      res.max_orientation_error_deg = std::max(res.max_orientation_error_deg, std::abs(phi_err));
      if (!std::isfinite(dev)) res.max_ee_deviation_m = INFINITY;
    }
    if (keep_rows)
      res.rows.push_back({t, q(0), q(1), q(2), qd(0), qd(1), qd(2), tau(0), tau(1), tau(2), pose(0), pose(1), dev,
                          pose(2), phi_d, phi_err});
  }

  const PaperScenarioOptions& o;
  const PaperCaseModels& models;
  Mat<double, 3, 3> nominal_inertia;
  PlanarKinematics<double, 3> kin;
  Vec<double, 3> pose0;
  OrientationSwing swing;
  Refs refs;
  double phi_d = 0.0;
};

// The true arm at the initial posture.
PlanarPlant<double, 3> make_plant(const PaperCaseModels& models, const PaperScenarioOptions& o) {
  PlanarPlant<double, 3>::Config pc;
  pc.model = models.plant;
  pc.period = o.period;
  pc.substeps = o.substeps;
  PlanarPlant<double, 3> plant(pc);
  plant.reset(o.initial_posture);
  return plant;
}

// The loop's torque envelope: the scenario's limits.
hal::TorqueEnvelope<double, 3> envelope(const PaperScenarioOptions& o) {
  hal::TorqueEnvelope<double, 3> e;
  e.limit.setConstant(o.torque_limit);
  e.rate_limit.setConstant(o.torque_rate_limit);
  return e;
}

template <typename Controller>
void run_through_loop(Controller& controller, PaperController which, PaperModelError err,
                      const PaperScenarioOptions& o, const PaperCaseModels& models, const NominalInertia& nominal,
                      bool keep_rows, PaperCaseResult& res) {
  PlanarPlant<double, 3> plant = make_plant(models, o);

  PaperProbe probe(o, models, nominal);
  res.controller = which;
  res.model_error = err;
  const long steps = static_cast<long>(std::llround((o.settle_time + o.duration) / o.period));
  if (keep_rows) res.rows.reserve(static_cast<std::size_t>(steps) + 1);
  auto references_at = [&](hal::TimeNs stamp) -> const Refs& { return probe.references(static_cast<double>(stamp) * 1e-9); };
  auto after_cycle = [&](const Vec<double, 3>& tau, const auto& task) {
    if (is_fault(task.last_status())) res.faulted = true;
    probe.record(plant.time(), plant.q(), plant.qd(), tau, keep_rows, res);
  };
  ScenarioClock clock(o.realtime);
  const InProcessRunStats stats =
      run_in_process_loop(clock, plant, controller, envelope(o), kPaperSchedule, static_cast<std::uint64_t>(steps) + 1,
                          references_at, after_cycle, o.realtime ? stdout : nullptr);
  res.safe_stop = stats.safe_stop;
  res.loop = stats.loop;
  res.wakeup_latency = stats.wakeup_latency;
  res.control_compute = stats.control_compute;
}
}  // namespace

PaperCaseResult run_paper_case(PaperController which, PaperModelError err, const PaperScenarioOptions& o,
                               const NominalInertia& nominal, bool keep_rows) {
  PaperCaseResult res;
  const PaperCaseModels models = paper_case_models(err, o.relative_error);
  const Gains gains = make_gains(o);
  const Vec<double, 3> limit = Vec<double, 3>::Constant(o.torque_limit);
  switch (which) {
    case PaperController::osftde: {
      Osftde c({models.controller_inertia, nominal.inverse, o.period, gains, limit});
      run_through_loop(c, which, err, o, models, nominal, keep_rows, res);
      break;
    }
    case PaperController::osf: {
      Osf c({models.controller_inertia, models.controller_nonlinear, gains, limit});
      run_through_loop(c, which, err, o, models, nominal, keep_rows, res);
      break;
    }
    case PaperController::pseudo_inverse: {
      Pinv c({models.controller_nonlinear, gains, limit});
      run_through_loop(c, which, err, o, models, nominal, keep_rows, res);
      break;
    }
  }
  return res;
}

namespace {

// The OSFTDE case over any bus, measured from the samples (see the header).
template <typename Bus>
BusCaseResult run_osftde_on_bus(Bus& bus, PaperModelError err, const PaperScenarioOptions& o,
                                const NominalInertia& nominal, bool keep_rows, const BusCaseOptions& b) {
  BusCaseResult out;
  PaperCaseResult& res = out.paper;
  res.controller = PaperController::osftde;
  res.model_error = err;
  const PaperCaseModels models = paper_case_models(err, o.relative_error);
  const Vec<double, 3> limit = Vec<double, 3>::Constant(o.torque_limit);
  Osftde controller({models.controller_inertia, nominal.inverse, o.period, make_gains(o), limit});

  PaperProbe probe(o, models, nominal);
  const std::uint64_t steps = static_cast<std::uint64_t>(std::llround((o.settle_time + o.duration) / o.period));
  if (keep_rows) res.rows.reserve(static_cast<std::size_t>(steps) + 1);
  auto references = [&](double t) -> const Refs& { return probe.references(t); };
  auto record = [&](double t, const Vec<double, 3>& q, const Vec<double, 3>& qd, const Vec<double, 3>& tau,
                    StepStatus status) {
    if (is_fault(status)) res.faulted = true;
    probe.record(t, q, qd, tau, keep_rows, res);
  };
  out.loop = run_case_on_bus(bus, controller, envelope(o), kPaperSchedule, steps, o.realtime, b, references, record,
                             out.running_cycles);
  res.safe_stop = out.loop.stop_reason != hal::SafeStopReason::none && out.loop.stop_reason != hal::SafeStopReason::requested;
  res.loop = out.loop.loop;
  res.wakeup_latency = out.loop.wakeup_latency;
  res.control_compute = out.loop.control_compute;
  return out;
}

}  // namespace

BusCaseResult run_paper_osftde_over_can(hal::canopen::CanOpenMaster& master, PaperModelError e,
                                        const PaperScenarioOptions& o, const NominalInertia& nominal, bool keep_rows,
                                        const BusCaseOptions& b) {
  hal::canopen::CanOpenBus<double, 3> bus(master);
  return run_osftde_on_bus(bus, e, o, nominal, keep_rows, b);
}

BusCaseResult run_paper_osftde_joint_mapped(const hal::canopen::JointChannel* map, PaperModelError e,
                                            const PaperScenarioOptions& o, const NominalInertia& nominal,
                                            bool keep_rows, int torque_delay, int told_delay) {
  const PaperCaseModels models = paper_case_models(e, o.relative_error);
  PlanarPlant<double, 3> plant = make_plant(models, o);
  InProcessBus<double, 3, PlanarPlant<double, 3>> inner(plant);
  JointMapBus<InProcessBus<double, 3, PlanarPlant<double, 3>>> bus(inner, map, torque_delay);
  PaperScenarioOptions virtual_time = o;
  virtual_time.realtime = false;
  BusCaseOptions b;
  b.actuation_delay = told_delay >= 0 ? told_delay : torque_delay;  // which torque acted when
  return run_osftde_on_bus(bus, e, virtual_time, nominal, keep_rows, b);
}

}  // namespace osftde::sim
