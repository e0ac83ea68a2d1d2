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
using Arm = PaperArm;
using Osftde = PaperOsftde;
using Osf = OsfController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
using Pinv = PseudoInverseController<Arm, EndEffectorPositionTask, EndEffectorOrientationTask>;
PlanarPlant<double, 3> make_plant(const PaperCaseModels& models, const PaperScenarioOptions& o) {
  return make_paper_plant(models, o);
}

// One CSV row (PaperCaseResult::columns()): the state, the torque, what the cycle measured.
void keep_row(PaperCaseResult& res, double t, const Vec<double, 3>& q, const Vec<double, 3>& qd,
              const Vec<double, 3>& tau, const PaperCycle& c) {
  res.rows.push_back({t, q(0), q(1), q(2), qd(0), qd(1), qd(2), tau(0), tau(1), tau(2), c.pose(0), c.pose(1),
                      c.ee_deviation, c.pose(2), c.phi_d, c.orientation_error_deg});
}

void take_metrics(PaperCaseResult& res, const PaperMetrics& m) {
  res.max_ee_deviation_m = m.max_ee_deviation_m;
  res.max_orientation_error_deg = m.max_orientation_error_deg;
  res.max_tde_energy_norm = m.max_tde_energy_norm;
  res.max_tde_norm2 = m.max_tde_norm2;
}
}  // namespace

std::vector<std::string> PaperCaseResult::columns() {
  return {"t",   "q0",   "q1",   "q2",     "qd0", "qd1",   "qd2",        "tau0",
          "tau1", "tau2", "ee_x", "ee_y", "ee_dev", "phi", "phi_d", "phi_err_deg"};
}

namespace {

// One row of the table through the shared case (paper_case.hpp) on the host's clock.
template <typename Controller>
void run_through_loop(Controller& controller, PaperController which, PaperModelError err,
                      const PaperScenarioOptions& o, const PaperCaseModels& models, const NominalInertia& nominal,
                      bool keep_rows, PaperCaseResult& res) {
  res.controller = which;
  res.model_error = err;
  if (keep_rows) res.rows.reserve(static_cast<std::size_t>(paper_cycles(o)));
  PaperMetrics m;
  auto keep = [&](double t, const Vec<double, 3>& q, const Vec<double, 3>& qd, const Vec<double, 3>& tau,
                  const PaperCycle& c) {
    if (keep_rows) keep_row(res, t, q, qd, tau, c);
  };
  ScenarioClock clock(o.realtime);
  const InProcessRunStats stats = run_paper_in_process(clock, controller, o, models, nominal, m, res.faulted, keep,
                                                       o.realtime ? stdout : nullptr);
  take_metrics(res, m);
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
  const PaperGains gains = paper_gains(o);
  const Vec<double, 3> limit = Vec<double, 3>::Constant(o.torque_limit);
  switch (which) {
    case PaperController::osftde: {
      Osftde c(paper_osftde_config(models, nominal, o));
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
  Osftde controller(paper_osftde_config(models, nominal, o));

  PaperProbe probe(o, models, nominal);
  const std::uint64_t steps = paper_cycles(o) - 1;
  if (keep_rows) res.rows.reserve(static_cast<std::size_t>(steps) + 1);
  PaperMetrics m;
  auto references = [&](double t) -> const PaperReferences& { return probe.references(t); };
  auto record = [&](double t, const Vec<double, 3>& q, const Vec<double, 3>& qd, const Vec<double, 3>& tau,
                    StepStatus status) {
    if (is_fault(status)) res.faulted = true;
    const PaperCycle c = probe.record(t, q, m);
    if (keep_rows) keep_row(res, t, q, qd, tau, c);
  };
  out.loop = run_case_on_bus(bus, controller, paper_envelope(o), kPaperSchedule, steps, o.realtime, b, references, record,
                             out.running_cycles);
  take_metrics(res, m);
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
