// The OSFTDE paper's experiment (section III.A, Table I, Figs. 2-3) on the
// 3-DOF planar arm: primary task the end-effector (x, y) held at its initial
// position, secondary task the end-effector orientation tracking a smooth
// swing in the null space of the first.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "osftde/hal/control_loop.hpp"
#include "osftde/hal/canopen/master.hpp"
#include "osftde/sim/bus_case.hpp"
#include "osftde/planar_chain.hpp"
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
  // [N m/s] per joint, the loop's envelope (hal/torque_envelope.hpp): above
  // the 8.8e3 N m/s of OSFTDE's step from its first (history-free) torque to
  // holding, so that the envelope never acts on the paper's scenario.
  double torque_rate_limit = 2e4;
  bool realtime = false;             // pace the loop on the wall clock instead of simulated time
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
};

struct PaperCaseResult {
  PaperController controller;
  PaperModelError model_error;
  double max_ee_deviation_m = 0.0;
  double max_orientation_error_deg = 0.0;
  bool faulted = false;
  // TDE stability condition along the path actually flown, with the plant's
  // true A(q) and the A_bar of the case: max over time of the energy norm and
  // of the 2-norm of I - A(q)^-1 A_bar.
  double max_tde_energy_norm = 0.0;
  double max_tde_norm2 = 0.0;
  bool safe_stop = false;             // the control task latched a safe stop
  hal::LoopCounters loop{};           // ticks, overruns, skipped ticks
  hal::LatencyHistogram<> wakeup_latency{};   // meaningful with realtime pacing
  hal::LatencyHistogram<> control_compute{};  // control task incl. the in-process plant step
  // Time series, one row per control step: t, q0..2, qd0..2, tau0..2,
  // ee_x, ee_y, ee_dev, phi, phi_d, phi_err_deg.
  std::vector<std::vector<double>> rows;
  static std::vector<std::string> columns();
};

// Models of each case: the true plant, and what the controller believes.
struct PaperCaseModels {
  PlanarChain<double, 3> plant;
  PlanarChain<double, 3> controller_inertia;    // A_hat for the OSF, grid model for A_bar
  PlanarChain<double, 3> controller_nonlinear;  // b_hat + g_hat for the OSF
};
PaperCaseModels paper_case_models(PaperModelError e, double relative_error);

PaperCaseResult run_paper_case(PaperController c, PaperModelError e, const PaperScenarioOptions& o,
                               const NominalInertia& nominal, bool keep_rows);

// The OSFTDE row of the experiment over a bus the caller does not simulate:
// the firmware's CANopen bus (HIL), or the in-process bus seen through the
// joint map (sim/joint_map_bus.hpp), which is what the HIL run must equal.
// No plant on this side: metrics and rows come from the measured joint state
// (encoder-quantized), and the scenario's time starts at the first sample in
// running mode (bring-up and enabling take ticks before it). After the last
// scored sample the drives are quick-stopped and the loop runs until they
// report standstill. `stop` (SIGINT) ends the run early the same way.
struct BusCaseResult {
  PaperCaseResult paper;
  hal::ControlLoopStats loop{};
  std::uint64_t running_cycles = 0;
};
BusCaseResult run_paper_osftde_over_can(hal::canopen::CanOpenMaster& master, PaperModelError e,
                                        const PaperScenarioOptions& o, const NominalInertia& nominal, bool keep_rows,
                                        const BusCaseOptions& b);
// torque_delay 1: each torque acts one cycle later (JointMapBus), as over drives
// that actuate at the next SYNC (drive_emulator --rpdo-delay 1); the control
// task is told so (ControlTask::Config::actuation_delay), unless
// `told_delay` says otherwise (>= 0: what it is told instead).
BusCaseResult run_paper_osftde_joint_mapped(const hal::canopen::JointChannel* map, PaperModelError e,
                                            const PaperScenarioOptions& o, const NominalInertia& nominal,
                                            bool keep_rows, int torque_delay = 0, int told_delay = -1);

}  // namespace osftde::sim
