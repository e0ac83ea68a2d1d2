// The OSFTDE paper's experiment (section III.A, Table I) as one case through
// the firmware's loop, on any clock: the models, the swing, the schedule, the
// probe that scores Table I's metrics, and the run. Portable (no OS header,
// no allocation, no files or stdio): the host's scenarios
// (paper_scenario.hpp: CSV rows, JSON, the sweep, the other controllers)
// and the Cortex-M7 image (targets/cortex_m7) both run their cases through
// run_paper_in_process() below.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "osftde/controllers/osftde.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/hal/schedule.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/in_process_run.hpp"
#include "osftde/sim/nominal_inertia_design.hpp"
#include "osftde/sim/planar_plant.hpp"
#include "osftde/types.hpp"

namespace osftde::sim {

enum class PaperController { pseudo_inverse, osf, osftde };
enum class PaperModelError { none, inertia_5pct, params_5pct, payload_5pct };

const char* to_string(PaperController c);
const char* to_string(PaperModelError e);

// Everything the experiment is parameterised by; the defaults are the
// scenario the README reports.
struct PaperScenarioOptions {
  double period = 1e-3;              // control period L [s]
  int substeps = 10;                 // plant RK4 steps per period
  double settle_time = 1.0;          // hold the initial references first [s]; not scored
  double duration = 4.0;             // swing, scored [s]
  Vec<double, 3> initial_posture = Vec<double, 3>(30.0, 60.0, 30.0) * (kPi / 180.0);  // q(0) [rad]
  double swing_amplitude_deg = 10.0; // orientation swing Delta
  double swing_period = 2.0;         // [s]
  double kp_position = 100.0, kv_position = 20.0;        // task 1 gains (eq. 21)
  double kp_orientation = 100.0, kv_orientation = 20.0;  // task 2 gains
  double relative_error = 0.05;      // the "5%"
  double torque_limit = 200.0;       // [N m] per joint: the controllers' clamp and the loop's envelope
  // [N m/s] per joint, the loop's envelope (hal/safety_envelope.hpp): above
  // the 8.8e3 N m/s of OSFTDE's step from its first (history-free) torque to
  // holding, so that the envelope does not act on Table I.
  double torque_rate_limit = 2e4;
  // The loop's joint range and velocity limit, per joint (the paper states
  // none for its arm): +/- 170 deg, 2 pi rad/s, above what the scenarios
  // command, so that neither acts on Table I; the shield's zone 10 deg.
  double joint_limit = 170.0 * kPi / 180.0;        // [rad]
  double joint_velocity_limit = 2.0 * kPi;         // [rad/s]
  double joint_margin = 10.0 * kPi / 180.0;        // [rad]
  bool realtime = false;             // pace the loop on the wall clock instead of simulated time
  // Beyond the paper, all off by default (Table I's case): what the drives
  // measure (drive_sensing.hpp; default: the true state), the plant's joint
  // friction (rigid_body_plant.hpp), and OSFTDE's options (osftde.hpp).
  SensorModel<double, 3> sensing{};
  FrictionModel<double, 3> friction{};
  double tde_filter_cutoff = 0.0;      // OsftdeController::Config::estimate_filter_cutoff [Hz]
  double tde_ideal_velocity_gain = 0.0;  // Config::correction.ideal_velocity_gain [1/s]
  double tde_switching_gain = 0.0;       // Config::correction.switching_gain [task unit/s^2]
  double tde_boundary_layer = 1e-3;      // Config::correction.boundary_layer [task unit/s]
  // With a scheduled A_bar (NominalInertia::schedule): Config::schedule_recompute_estimate
  // (false only to compare, in the tests, with the estimate kept across a switch).
  bool tde_schedule_recompute = true;
};

// Desired orientation phi_d(t) = phi_0 + Delta s(t), s = ((1 - cos w t) / 2)^2:
// starts and returns with zero velocity and zero acceleration.
struct OrientationSwing {
  double phi0 = 0.0, amplitude = 0.0, omega = 0.0;
  void sample(double t, double& phi, double& phid, double& phidd) const;
};

// Nominal inertia the OSFTDE rows use, as emitted by the offline tool.
struct NominalInertia {
  Mat<double, 3, 3> inverse;  // A_bar^-1
  // Beyond the paper: a configuration-scheduled A_bar (then `inverse` is not
  // used); nullptr = the constant A_bar (Table I).
  const NominalInertiaSchedule<3>* schedule = nullptr;
};

// Models of each case: the true plant, and what the controller believes.
struct PaperCaseModels {
  PlanarChain<double, 3> plant;
  PlanarChain<double, 3> controller_inertia;    // A_hat for the OSF, grid model for A_bar
  PlanarChain<double, 3> controller_nonlinear;  // b_hat + g_hat for the OSF
};
PaperCaseModels paper_case_models(PaperModelError e, double relative_error);

using PaperArm = PlanarChain<double, 3>;
using PaperOsftde = OsftdeController<PaperArm, EndEffectorPositionTask, EndEffectorOrientationTask>;
using PaperReferences = PaperOsftde::References;  // the same tasks for every controller of the table
using PaperGains = PaperOsftde::Gains;

PaperGains paper_gains(const PaperScenarioOptions& o);
// The OSFTDE of the table's rows, on the controller's model and the offline A_bar.
PaperOsftde::Config paper_osftde_config(const PaperCaseModels& models, const NominalInertia& nominal,
                                        const PaperScenarioOptions& o);

// Control 1 kHz, supervision 100 Hz, telemetry 10 Hz; budgets checked at compile time.
inline constexpr hal::StaticSchedule<3> kPaperSchedule{
    1'000'000, 100, {{{"control", 1, 600'000}, {"supervision", 10, 100'000}, {"telemetry", 100, 200'000}}}};
static_assert(kPaperSchedule.valid(), "the paper scenario's schedule must fit its tick");

// Control cycles of a run: the hold and the swing, and the sample at t = 0.
inline std::uint64_t paper_cycles(const PaperScenarioOptions& o) {
  return static_cast<std::uint64_t>(std::llround((o.settle_time + o.duration) / o.period)) + 1;
}

// Table I's metrics, scored after the hold, and the TDE stability condition
// along the path actually flown, with the plant's true A(q) and the A_bar of
// the case: max over time of the energy norm and of the 2-norm of I - A(q)^-1 A_bar.
struct PaperMetrics {
  double max_ee_deviation_m = 0.0;
  double max_orientation_error_deg = 0.0;
  double max_tde_energy_norm = 0.0;
  double max_tde_norm2 = 0.0;
};

// What one cycle measured (a CSV row's task columns).
struct PaperCycle {
  Vec<double, 3> pose;  // ee_x, ee_y, phi
  double ee_deviation = 0.0;
  double phi_d = 0.0;
  double orientation_error_deg = 0.0;
};

// The scenario's references and its measurements, for the in-process runs
// (measured on the plant's true state) and the runs over a bus (on the
// measured joint state): one copy of the swing and of Table I's metrics.
struct PaperProbe {
  static constexpr double kRadToDeg = 180.0 / kPi;

  PaperProbe(const PaperScenarioOptions& opts, const PaperCaseModels& m, const NominalInertia& nominal)
      : o(opts),
        models(m),
        nominal_inertia(nominal.inverse.llt().solve(Mat<double, 3, 3>::Identity())),
        schedule(nominal.schedule) {
    forward_kinematics(models.plant, o.initial_posture, kin);
    pose0 = end_effector_pose(kin);
    swing = {pose0(2), o.swing_amplitude_deg / kRadToDeg, 2.0 * kPi / o.swing_period};
    std::get<0>(refs).position = pose0.head<2>();
    phi_d = pose0(2);
  }

  // The task references at scenario time t: hold, then the swing.
  const PaperReferences& references(double t) {
    const bool swinging = t >= o.settle_time - 0.5 * o.period;
    double phid_d, phidd_d;
    swing.sample(swinging ? t - o.settle_time : 0.0, phi_d, phid_d, phidd_d);
    std::get<1>(refs).position(0) = phi_d;
    std::get<1>(refs).velocity(0) = phid_d;
    std::get<1>(refs).acceleration(0) = phidd_d;
    return refs;
  }

  // Table I's metrics at scenario time t (scored after the hold), and what the cycle measured.
  PaperCycle record(double t, const Vec<double, 3>& q, PaperMetrics& m) {
    forward_kinematics(models.plant, q, kin);
    PaperCycle c;
    c.pose = end_effector_pose(kin);
    c.ee_deviation = (c.pose.head<2>() - pose0.head<2>()).norm();
    c.phi_d = phi_d;
    c.orientation_error_deg = wrap_angle(phi_d - c.pose(2)) * kRadToDeg;
    if (schedule) follow_schedule(q);
    if (t >= o.settle_time - 0.5 * o.period) {
      const Mat<double, 3, 3> a_true = mass_matrix(models.plant, kin);
      m.max_tde_energy_norm = std::max(m.max_tde_energy_norm, tde_energy_norm<double, 3>(a_true, nominal_inertia));
      m.max_tde_norm2 = std::max(m.max_tde_norm2, tde_norm2<double, 3>(a_true, nominal_inertia));
      m.max_ee_deviation_m = std::max(m.max_ee_deviation_m, c.ee_deviation);
      m.max_orientation_error_deg = std::max(m.max_orientation_error_deg, std::abs(c.orientation_error_deg));
      if (!std::isfinite(c.ee_deviation)) m.max_ee_deviation_m = INFINITY;
    }
    return c;
  }

  // The A_bar the scheduled controller selected at q (the same rule: the
  // current cell kept within its hysteresis, else the cell of q).
  void follow_schedule(const Vec<double, 3>& q) {
    if (cell >= 0 && schedule_cell_holds<double, 3>(*schedule, cell, q)) return;
    cell = schedule_cell<double, 3>(*schedule, q);
    nominal_inertia = schedule_matrix<double, 3>(schedule->nominal_inertia, cell);
  }

  const PaperScenarioOptions& o;
  const PaperCaseModels& models;
  Mat<double, 3, 3> nominal_inertia;
  const NominalInertiaSchedule<3>* schedule = nullptr;
  int cell = -1;
  PlanarKinematics<double, 3> kin;
  Vec<double, 3> pose0;
  OrientationSwing swing;
  PaperReferences refs;
  double phi_d = 0.0;
};

// The true arm at the initial posture.
PlanarPlant<double, 3> make_paper_plant(const PaperCaseModels& models, const PaperScenarioOptions& o);

// The loop's safety envelope (hal/safety_envelope.hpp): the scenario's limits.
inline hal::SafetyEnvelope<double, 3> paper_envelope(const PaperScenarioOptions& o) {
  hal::SafetyEnvelope<double, 3> e;
  e.limit.setConstant(o.torque_limit);
  e.rate_limit.setConstant(o.torque_rate_limit);
  e.position_min.setConstant(-o.joint_limit);
  e.position_max.setConstant(o.joint_limit);
  e.velocity_limit.setConstant(o.joint_velocity_limit);
  e.position_margin.setConstant(o.joint_margin);
  return e;
}

// One case through the firmware's loop against the in-process plant, on
// `clock`: metrics into `m`, `faulted` set when a step reported a fault, and
// `on_cycle(t, q, qd, tau, cycle)` after every control cycle with the plant's
// true state and the torque the task commanded (the host keeps CSV rows).
template <typename Clock, typename Controller, typename OnCycle>
InProcessRunStats run_paper_in_process(Clock& clock, Controller& controller, const PaperScenarioOptions& o,
                                       const PaperCaseModels& models, const NominalInertia& nominal,
                                       PaperMetrics& m, bool& faulted, OnCycle&& on_cycle,
                                       std::FILE* report = nullptr) {
  PlanarPlant<double, 3> plant = make_paper_plant(models, o);
  PaperProbe probe(o, models, nominal);
  auto references_at = [&](hal::TimeNs stamp) -> const PaperReferences& {
    return probe.references(static_cast<double>(stamp) * 1e-9);
  };
  auto after_cycle = [&](const Vec<double, 3>& tau, const auto& task) {
    if (is_fault(task.last_status())) faulted = true;
    const PaperCycle c = probe.record(plant.time(), plant.q(), m);
    on_cycle(plant.time(), plant.q(), plant.qd(), tau, c);
  };
  return run_in_process_loop(clock, plant, controller, paper_envelope(o), kPaperSchedule, paper_cycles(o), references_at,
                             after_cycle, report);
}

}  // namespace osftde::sim
