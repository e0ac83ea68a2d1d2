// The overactuated arm of the Gauss-principle paper (Peters et al. 2005, Sec.
// III-A2, eqs. 20-24), which the paper derives but could not test ("due to a
// lack of hardware and realistic simulators"), in simulation: a 2-DOF planar
// arm of two uniform rods (0.5 m, 1 kg each, gravity 9.81 m/s^2 in the plane,
// along -y), driven by agonist-antagonist actuators through a constant
// actuation matrix D, D u = M(q) q-ddot + C + G (20). The controller is
// OveractuatedController (core/include/osftde/controllers/overactuated.hpp,
// Theorem 1 with D, metric N = diag(w), pretension u1); the plant
// (RigidBodyPlant, RK4 sub-steps) gets the joint torque tau = D u of the
// commanded (clamped) actuator forces u.
//
// The joints track q_d,i(t) = q_start,i + a_i (1 - cos(omega_i t)) / 2, which
// starts at rest (q-dot_d(0) = 0) at the plant's initial posture. The
// controller's model is the plant's, so the error left is the zero-order
// hold's: it scales with the period and does not change with the sub-steps.
//
// The cases (names as in the results):
//   pairs_identity              D of (21), moment arm l, N = I, u1 = 0: the paper's (23)-(24)
//   pairs_pretension            the same D, u1 = c 1 (D 1 = 0), c = pretension_margin x the
//                               most negative command of pairs_identity, so that u >= 0
//   biarticular_identity        P = 6: the pairs and a biarticular pair spanning both joints,
//                               D = [-l, l, 0, 0, -lb0, lb0; 0, 0, -l, l, -lb1, lb1], N = I
//   biarticular_limit_weighted  the same D, N = diag(1 / u_max^2) (the actuators' limits)
//   biarticular_penalised       the same D, w = biarticular_penalty on the biarticular pair
//
// Each case checks at every step that D u equals the inverse-dynamics torque
// M(q) b + C + G (b the commanded acceleration of (17)) while nothing is
// clamped, computed here from core's planar_chain functions, not the
// controller's.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "osftde/types.hpp"

namespace osftde::sim {

// The most actuators of any case; the per-actuator fields and the CSV's u
// columns are padded to it (zeros beyond a case's own P).
constexpr int kOveractuatedMaxActuators = 6;
using ActuatorVec = Vec<double, kOveractuatedMaxActuators>;

struct OveractuatedOptions {
  double period = 1e-3;     // 1 kHz control
  int substeps = 10;        // plant RK4 steps per period
  double duration = 4.0;    // [s] of simulated time
  double link_length = 0.5, link_mass = 1.0, gravity = 9.81;  // two uniform rods
  Vec<double, 2> q_start = Vec<double, 2>(-1.2, 0.6);           // [rad], the plant's start and q_d(0)
  Vec<double, 2> amplitude = Vec<double, 2>(0.8, 1.0);          // a_i [rad], peak to peak
  Vec<double, 2> cycle_time = Vec<double, 2>(2.0, 1.5);         // 2 pi / omega_i [s]
  double kp = 100.0, kd = 20.0;  // K_P, K_D of (17), per joint
  double moment_arm = 0.05;      // l [m] of (21), every monoarticular actuator
  Vec<double, 2> biarticular_arm = Vec<double, 2>(0.04, 0.03);  // lb0, lb1 [m]: the biarticular pair at each joint
  // u_max [N] per actuator: the clamp (actuator_limit) in every case and the
  // metric of biarticular_limit_weighted. Shoulder pair, elbow pair, biarticular pair.
  ActuatorVec actuator_limit = (ActuatorVec() << 1000, 1000, 600, 600, 400, 400).finished();
  double pretension_margin = 1.25;  // c = margin x (-min u of pairs_identity)
  double biarticular_penalty = 10.0;  // w of the biarticular pair in biarticular_penalised
  // |D u - tau_id|_inf <= tolerance (1 + |tau_id|_inf) counts as equal (round-off).
  double mismatch_tolerance = 1e-9;
};

// The reference of every joint and its derivatives at time t.
struct OveractuatedTrajectory {
  Vec<double, 2> q_start = Vec<double, 2>::Zero(), amplitude = Vec<double, 2>::Zero();
  Vec<double, 2> omega = Vec<double, 2>::Ones();  // [rad/s]
  void sample(double t, Vec<double, 2>& q, Vec<double, 2>& qd, Vec<double, 2>& qdd) const;
};
OveractuatedTrajectory overactuated_trajectory(const OveractuatedOptions& o);

struct OveractuatedCaseResult {
  std::string name;
  int actuators = 0;                             // P
  Mat<double, 2, kOveractuatedMaxActuators> actuation = Mat<double, 2, kOveractuatedMaxActuators>::Zero();  // D, padded
  ActuatorVec metric = ActuatorVec::Zero();      // w of N = diag(w)
  ActuatorVec pretension = ActuatorVec::Zero();  // u1
  ActuatorVec limit = ActuatorVec::Zero();       // actuator_limit
  long steps = 0;
  double rms_error_rad = 0.0;  // of |q_d - q|_2 over the steps
  double max_error_rad = 0.0;
  double effort = 0.0;                        // sum over steps of |u|^2 dt [N^2 s]
  ActuatorVec peak_u = ActuatorVec::Zero();   // max |u_i| [N]
  double min_u = 0.0, max_u = 0.0;            // over every actuator and step [N]
  long negative_steps = 0;                    // steps with some u_i < 0 (an actuator pushes)
  long clamped_steps = 0;                     // status torque_saturated
  bool faulted = false;
  std::string fault;                          // the latched status, "" if none
  long mismatch_steps = 0;                    // unclamped steps with D u != tau_id beyond round-off
  double max_mismatch = 0.0;                  // the largest |D u - tau_id|_inf / (1 + |tau_id|_inf), unclamped steps
  double biarticular_effort = 0.0;            // sum (u4^2 + u5^2) dt [N^2 s] (0 without the pair)
  double biarticular_effort_share = 0.0;      // sum (u4^2 + u5^2) / sum |u|^2 (0 without the pair)
  double biarticular_torque_share = 0.0;      // sum |D_b u_b|_2 / sum |D u|_2, D_b = D's columns 4, 5
  // One row per control step (columns()): the sample's t, q, q_d, q-dot, the
  // applied tau = D u, and u0..u5 (zeros beyond P).
  std::vector<std::vector<double>> rows;
  static std::vector<std::string> columns();
};

// The five cases in the order above (pairs_pretension's c from pairs_identity's run).
std::vector<OveractuatedCaseResult> run_overactuated_study(const OveractuatedOptions& o, bool keep_rows);
void print_overactuated_study(std::FILE* f, const std::vector<OveractuatedCaseResult>& cases);
// The scenario and the cases: the caller embeds it as the value of
// "overactuated" in results/contact_table.json.
nlohmann::ordered_json overactuated_json(const std::vector<OveractuatedCaseResult>& cases, const OveractuatedOptions& o);
bool write_overactuated_csv(const std::string& path, const OveractuatedCaseResult& r);

}  // namespace osftde::sim
