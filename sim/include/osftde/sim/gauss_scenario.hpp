// The Gauss-principle paper's experiment (Peters et al. 2005, Sec. IV, Table I,
// Figs. 2-4) in simulation: a 7-DOF arm (the Franka Panda of
// core/include/osftde/models/panda.hpp, standing in for the Sarcos Master Arm)
// tracks a planar figure eight with its tool point, at 8 s and 4 s per cycle,
// with the null-space posture PD u0 = M (K_P0 (q_rest - q) - K_D0 q-dot) and
// the same gains for every controller: the metrics M^-2 (eq. 31), M^-1
// (eq. 32), I (eq. 33), and OSFTDE (position task + null-space posture
// behaviour, nonlinearities by time-delay estimation).
//
// The figure eight lies in the vertical y-z plane through the tool position at
// the rest posture: z = z0 + h sin(theta), y = y0 + w sin(theta) cos(theta),
// theta the phase; with the defaults h = 0.05 m and w = 0.1 m it is 0.10 m tall
// and 0.10 m wide. The phase rate rises from 0 to 2 pi / T over a quintic ramp,
// so the reference starts at rest; the RMS error is taken over the two full
// cycles after the ramp.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "osftde/hal/cyclic_executive.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/sim/bus_case.hpp"
#include "osftde/spatial_chain.hpp"
#include "osftde/types.hpp"

namespace osftde::hal::canopen {
class CanOpenMaster;
struct JointChannel;
}  // namespace osftde::hal::canopen

namespace osftde::sim {

enum class GaussScenarioController { gauss_m2, gauss_m1, gauss_identity, osftde };
enum class GaussModelError { none, alternating_10pct };

const char* to_string(GaussScenarioController c);
const char* to_string(GaussModelError e);

struct GaussScenarioOptions {
  double period = 1e-3;  // 1 kHz control
  int substeps = 10;     // plant RK4 steps per period
  // Panda "ready" posture [rad]: rest posture and start.
  Vec<double, 7> rest_posture = (Vec<double, 7>() << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4).finished();
  double height = 0.05;      // h [m]: z swings +/- h
  double width = 0.1;        // w [m]: y swings +/- w/2
  double settle_time = 0.5;  // hold the centre first [s]
  double ramp_time = 2.0;    // phase-rate ramp [s]
  int scored_cycles = 2;
  double kp = 100.0, kd = 20.0;     // task gains K_P, K_D (eq. 25), all controllers
  double kp0 = 25.0, kd0 = 10.0;    // null-space posture gains K_P0, K_D0
  double relative_error = 0.10;     // the "10%" of the model error
  // Panda joint torque limits [N m] (datasheet): also tau_max of the metric.
  Vec<double, 7> torque_limit = (Vec<double, 7>() << 87, 87, 87, 87, 12, 12, 12).finished();
  // [N m/s] the loop's envelope (hal/safety_envelope.hpp), with torque_limit.
  // Not the Panda's datasheet 1000 N m/s: the scenario starts from zero
  // torque, and the first command (holding, up to 40 N m) would be ramped.
  Vec<double, 7> torque_rate_limit = Vec<double, 7>::Constant(1e5);
  // Panda joint range [rad] and velocity limits [rad/s] (datasheet), the
  // loop's envelope: the shield acts within `joint_margin` of the range, the
  // supervisor stops beyond it.
  Vec<double, 7> joint_min = (Vec<double, 7>() << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973).finished();
  Vec<double, 7> joint_max = (Vec<double, 7>() << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973).finished();
  Vec<double, 7> joint_velocity_limit = (Vec<double, 7>() << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61).finished();
  Vec<double, 7> joint_margin = Vec<double, 7>::Constant(0.1);
  // OSFTDE's A_bar = s A_model(q_rest) is chosen offline, at build time
  // (targets/nominal_inertia_tool; grid and criterion in
  // cmake/panda_nominal_inertia.cmake): sim/gauss_nominal_inertia.hpp.
};

// A phase whose rate rises from 0 to omega over a quintic ramp of `ramp`
// seconds starting at `settle` (0 before): theta, theta-dot, theta-ddot at t.
void ramped_phase(double t, double omega, double settle, double ramp, double& theta, double& theta_d,
                  double& theta_dd);

// Phase of the figure eight and its derivatives.
struct FigureEight {
  Vec<double, 3> centre = Vec<double, 3>::Zero();
  double height = 0.05, width = 0.1, omega = 0.0, settle = 0.0, ramp = 1.0;
  // Reference position, velocity and acceleration at time t.
  void sample(double t, Vec<double, 3>& x, Vec<double, 3>& xd, Vec<double, 3>& xdd) const;
};

// A_bar for one controller model (from the generated header of that model:
// gauss_nominal_inertia(), sim/gauss_nominal_inertia.hpp).
struct GaussNominalInertia {
  Mat<double, 7, 7> nominal_inertia = Mat<double, 7, 7>::Identity();
  Mat<double, 7, 7> nominal_inertia_inverse = Mat<double, 7, 7>::Identity();
  double scale = 1.0, worst_energy_norm = 0.0;
  bool admissible = false;
  // Beyond the paper: a configuration-scheduled A_bar (OsftdeController::Config::schedule);
  // nullptr = the constant pair above.
  const NominalInertiaSchedule<7>* schedule = nullptr;
};

// True plant and the controller's model for a model error.
struct GaussCaseModels {
  SpatialChain<double, 7> plant;
  SpatialChain<double, 7> controller;
};
GaussCaseModels gauss_case_models(GaussModelError e, double relative_error);

struct GaussCaseResult {
  GaussScenarioController controller;
  GaussModelError model_error;
  double cycle_time = 0.0;            // [s]
  double rms_error_m = 0.0;           // over the scored cycles
  double max_error_m = 0.0;
  double max_tde_energy_norm = 0.0;   // OSFTDE rows: along the path, true A(q)
  long saturated_steps = 0;
  bool faulted = false;
  bool safe_stop = false;
  // One row per control step: t, q0..q6, qd0..qd6, tau0..tau6, x, y, z, x_d, y_d, z_d, error_m.
  std::vector<std::vector<double>> rows;
  static std::vector<std::string> columns();
};

GaussCaseResult run_gauss_case(GaussScenarioController c, GaussModelError e, double cycle_time,
                               const GaussScenarioOptions& o, const GaussNominalInertia& nominal, bool keep_rows);

struct GaussTableRow {
  GaussScenarioController controller;
  GaussModelError model_error;
  GaussCaseResult slow, fast;
};

// Every controller x model error at 8 s and 4 s per cycle; OSFTDE's A_bar
// nominal[0] for the exact model, nominal[1] for alternating_10pct
// (gauss_nominal_inertias(), sim/gauss_nominal_inertia.hpp).
std::vector<GaussTableRow> run_gauss_table1(const GaussScenarioOptions& o, const std::vector<GaussNominalInertia>& nominal,
                                            bool keep_rows);
void print_gauss_table1(std::FILE* f, const std::vector<GaussTableRow>& rows);
// results/gauss_table1.json: the scenario, OSFTDE's A_bar, the paper's rows and
// ours (a non-finite error as -1).
nlohmann::ordered_json gauss_table1_json(const std::vector<GaussTableRow>& rows, const GaussScenarioOptions& o,
                                         const std::vector<GaussNominalInertia>& nominal);
bool write_gauss_case_csv(const std::string& path, const GaussCaseResult& r);

// The OSFTDE row of the figure eight over a bus the caller does not simulate:
// the firmware's CANopen bus (HIL, the Panda's seven drives on one or more
// buses), or the in-process bus seen through the joint map
// (sim/joint_map_bus.hpp), which is what the HIL run must equal. As
// paper_scenario.hpp's over-bus case: no plant on this side, the metrics come
// from the measured (encoder-quantized) joint state, scenario time starts at
// the first sample in running mode, and after the last sample the drives are
// quick-stopped. end_time > 0 ends the run early (a part of the path); 0 runs
// settle + ramp + the scored cycles. The control period is o.period (the
// loop's tick and OSFTDE's L). torque_delay as in paper_scenario.hpp.
struct FigureEightBusResult {
  GaussCaseResult eight;
  hal::ControlLoopStats loop{};
  std::uint64_t running_cycles = 0;
};
FigureEightBusResult run_figure_eight_osftde_over_can(hal::canopen::CanOpenMaster& master, GaussModelError e,
                                                      double cycle_time, double end_time, const GaussScenarioOptions& o,
                                                      const GaussNominalInertia& nominal, bool keep_rows, bool realtime,
                                                      const BusCaseOptions& b);
FigureEightBusResult run_figure_eight_osftde_joint_mapped(const hal::canopen::JointChannel* map, GaussModelError e,
                                                          double cycle_time, double end_time,
                                                          const GaussScenarioOptions& o,
                                                          const GaussNominalInertia& nominal, bool keep_rows,
                                                          int torque_delay = 0);

}  // namespace osftde::sim
