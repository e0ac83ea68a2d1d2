// Contact on the Panda (issue 14): what neither seed paper could test.
//
// Press and slide. The Panda (the figure eight's robot, gains, null-space
// posture, limits and model error: gauss_scenario.hpp) holds its tool point
// (the flange origin: the contact point, tool offset r = 0) `gap` above a
// table, comes down onto it, settles at the desired normal force F_d and then
// draws a circle on the table at that force. The table is the plant's contact
// plane (sim/contact.hpp: Kelvin-Voigt normal, Coulomb friction through a
// tangential spring) and the flange carries a force/torque sensor with noise
// and a low-pass filter (sim/force_sensing.hpp), through the HAL's sample and
// ControlTask into the controllers that read it. Each controller runs through
// the firmware's loop (static schedule, ControlTask, envelope). The
// controllers and how each comes down:
//   gauss_impedance     Gauss (M^-1 metric), impedance (35)-(42) with the J^T F_C
//                       the paper omits, the measured F_C; the reference sinks to
//                       z_table - F_d / k_table - F_d / K_z (the static force is F_d).
//   gauss_hybrid        the same approach; once the sensor reads F_n > switch_force
//                       a sequencer switches the task to hybrid (43)-(46) (corrected:
//                       the force to exert in F), the plane through the tool, F_d.
//   osftde_impedance    OSFTDE, impedance (20), the measured F_e, the same reference.
//   osftde_impedance_unsensed   (20) with F_e = 0: the position law (21) (TDE absorbs F_e).
//   osftde_implicit_force       (24)-(25) along the table's normal (F_eid = F_d, so in free
//                       space the tool comes down at F_d / B_z), (20) across it.
//   osftde_implicit_force_unsensed  the same with F_e = 0: the method's promise.
// Metrics (true contact force from the plant, not the sensor): first contact,
// impact peak (max F_n before the slide), static force error at the end of the
// settle, RMS/max force error and RMS/max in-plane position error over the
// scored circle, steps out of contact while sliding, torque saturation, faults.
//
// Impedance fidelity. The same controllers (impedance modes) press on a
// frictionless wall of known stiffness with a preload and a reference that
// oscillates at three frequencies along its normal; the achieved impedance
// (Lambda, B, K along the normal) is identified by least squares from the
// true state and contact force over the run,
//   Lambda (z-ddot_d - z-ddot) + B (z-dot_d - z-dot) + K (z_d - z) = F_e,z   (19)
// and set beside the target.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "osftde/hal/control_task.hpp"
#include "osftde/sim/gauss_scenario.hpp"

namespace osftde::sim {

enum class ContactController {
  gauss_impedance,
  gauss_hybrid,
  osftde_impedance,
  osftde_impedance_unsensed,
  osftde_implicit_force,
  osftde_implicit_force_unsensed
};
const char* to_string(ContactController c);
inline constexpr ContactController kContactControllers[] = {
    ContactController::gauss_impedance,         ContactController::gauss_hybrid,
    ContactController::osftde_impedance,        ContactController::osftde_impedance_unsensed,
    ContactController::osftde_implicit_force,   ContactController::osftde_implicit_force_unsensed};

struct ContactScenarioOptions {
  GaussScenarioOptions panda{};   // robot, posture gains, limits, model error, period
  // The table: a horizontal plane `gap` below the tool point at the rest posture.
  double gap = 0.01;                    // [m]
  double table_stiffness = 3e4;         // k [N/m]
  double table_damping = 100.0;         // c [N s/m]
  double friction_coefficient = 0.3;    // mu
  double tangential_stiffness = 3e4;    // k_t [N/m]
  double tangential_damping = 100.0;    // c_t [N s/m]
  // The force/torque sensor (tared: no bias).
  double sensor_noise_force = 0.05;     // sigma [N] per axis
  double sensor_noise_moment = 0.002;   // sigma [N m] per axis
  double sensor_cutoff = 200.0;         // f_c [Hz]
  // Target impedance, the same along each axis: Lambda_d = m I, K_d = k I,
  // B_d = 2 zeta sqrt(k m) I (hybrid's in-plane gains: K_p = k / m, K_v = b / m).
  double impedance_mass = 2.0;          // [kg]
  double impedance_stiffness = 2000.0;  // [N/m]
  double impedance_damping_ratio = 1.0;
  double desired_force = 10.0;          // F_d [N], pressing on the table
  double switch_force = 5.0;            // gauss_hybrid: switch to hybrid at this measured F_n [N]
  // Timeline [s]: hold, approach (impedance reference), settle, slide.
  double hold_time = 0.2;
  double approach_time = 1.0;
  double slide_start = 2.0;
  double circle_radius = 0.05;          // [m]
  double circle_period = 4.0;           // [s]
  double circle_ramp = 1.0;             // phase-rate ramp [s] (quintic, as the figure eight's)
  int scored_circles = 1;
  // Safety of the run: a true normal force beyond this counts as a failure of
  // the row (the table would be damaged); the run goes on to its end.
  double force_alarm = 100.0;           // [N]
  // The loop's contact-force supervisor (hal::SafetyEnvelope::force_limit): +inf
  // (the table's runs) lets every law show what it does; a stated limit stops
  // the task (contact_force_limit). `force_sensor` false: no sensor on the flange.
  double force_limit = INFINITY;        // [N]
  bool force_sensor = true;

  double impedance_damping() const;
  double end_time() const { return slide_start + circle_ramp + scored_circles * circle_period; }
};

struct ContactCaseResult {
  ContactController controller;
  GaussModelError model_error;
  double first_contact_s = -1.0;     // -1: never touched
  double impact_peak_n = 0.0;        // max true F_n before the slide [N]
  double settle_force_error_n = 0.0; // mean F_n - F_d over the last 0.2 s before the slide [N]
  double rms_force_error_n = 0.0;    // over the scored circle
  double max_force_error_n = 0.0;
  double rms_plane_error_m = 0.0;    // in-plane distance to the reference, scored circle
  double max_plane_error_m = 0.0;
  double max_normal_force_n = 0.0;   // over the whole run
  long lost_contact_steps = 0;       // scored circle, F_n = 0
  long saturated_steps = 0;
  double switch_time_s = -1.0;       // gauss_hybrid: when the sequencer switched
  // The plant's sub-step rule rests on a stated lower bound of the tool's
  // apparent mass (contact.hpp); the run's smallest (x, y, z, every 10th step) beside it.
  double stated_apparent_mass_kg = 0.0;
  double min_apparent_mass_kg = 0.0;
  int substeps = 0;
  bool faulted = false;
  bool safe_stop = false;
  hal::SafeStopReason stop_reason = hal::SafeStopReason::none;
  bool force_alarm = false;
  // One row per control step (columns()).
  std::vector<std::vector<double>> rows;
  static std::vector<std::string> columns();
};

ContactCaseResult run_press_and_slide(ContactController c, GaussModelError e, const ContactScenarioOptions& o,
                                      const GaussNominalInertia& nominal, bool keep_rows, double end_time = 0.0);

struct FidelityOptions {
  double wall_stiffness = 5000.0;        // k_w [N/m], frictionless
  double wall_damping = 20.0;            // [N s/m]
  double preload_depth = 0.02;           // the reference's mean depth behind the surface [m]
  double ramp_time = 0.5;                // preload ramp [s]
  double settle_time = 0.5;              // after the ramp, before the identified window [s]
  double duration = 4.0;                 // from the ramp's end to the window's end [s]
  // The reference's oscillation along the normal: amplitude [m] at frequency [Hz].
  double amplitude[3] = {0.003, 0.002, 0.001};
  double frequency[3] = {0.5, 2.0, 6.0};

  double window_start() const { return ramp_time + settle_time; }
  double window_end() const { return ramp_time + duration; }
};

struct FidelityResult {
  ContactController controller;
  GaussModelError model_error;
  double inertia = 0.0, damping = 0.0, stiffness = 0.0;  // identified Lambda, B, K along the normal
  double fit_rms_n = 0.0;        // residual of the least-squares fit [N]
  double force_rms_n = 0.0;      // RMS of F_e,z over the window (the fit's scale)
  double mean_force_n = 0.0;
  double rms_position_error_m = 0.0;  // RMS of z_d - z over the window
  bool faulted = false, safe_stop = false;
};

FidelityResult run_impedance_fidelity(ContactController c, GaussModelError e, const ContactScenarioOptions& o,
                                      const FidelityOptions& f, const GaussNominalInertia& nominal);

void print_contact_table(std::FILE* out, const std::vector<ContactCaseResult>& rows,
                         const std::vector<FidelityResult>& fidelity, const ContactScenarioOptions& o);
// An object with the "press_and_slide" and "impedance_fidelity" members of
// results/contact_table.json (a non-finite measure as -1).
nlohmann::ordered_json contact_json(const std::vector<ContactCaseResult>& rows,
                                    const std::vector<FidelityResult>& fidelity, const ContactScenarioOptions& o,
                                    const FidelityOptions& fo);
bool write_contact_case_csv(const std::string& path, const ContactCaseResult& r);

}  // namespace osftde::sim
