// Host simulation image: the firmware's controllers against the in-process
// plant, running the OSFTDE paper's experiment (Table I, Figs. 2-3), then the
// Gauss-principle paper's (the 7-DOF figure eight, its Table I, Figs. 2-4),
// then what neither paper could test: contact (press and slide on a table,
// impedance fidelity) and the overactuated arm (results/contact_table.json).
//
//   host_sim [--out DIR] [--duration S] [--amplitude DEG] [--no-sweep] [--nominal-identity C] [--realtime]
//            [--no-gauss] [--gauss-only] [--no-contact] [--contact-only]
//
// Every case runs through the firmware loop (static schedule, control task,
// in-process bus over the plant), in simulated time unless --realtime paces
// it on the wall clock (POSIX clock_nanosleep, SCHED_FIFO and mlockall when
// permitted); --realtime skips the sweep and prints the loop's timing after
// each case, and whenever the process receives SIGUSR1. Beyond the papers, the
// sweep (--no-sweep leaves it out) has a configuration-scheduled A_bar column,
// and OSFTDE flies larger figure eights with the constant and the scheduled
// A_bar (results/gauss_larger_eights.json).
//
// --nominal-identity C replaces the tool's A_bar by C * I (kg m^2) in the
// OSFTDE rows, to compare with the textbook diagonal choice.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli.hpp"
#include "json_file.hpp"
#include "osftde/hal/linux/realtime.hpp"
#include "osftde/sim/contact_scenario.hpp"
#include "osftde/sim/gauss_nominal_inertia.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/overactuated_scenario.hpp"
#include "osftde/sim/paper_report.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct_schedule.hpp"
#include "osftde_generated/nominal_inertia_panda_schedule.hpp"

namespace {
void describe(const osftde::NominalInertiaTable<3>& t) {
  std::printf("A_bar[%s]: s = %.4f x A(q0); worst over +/-%.0f deg grid: energy norm %.3f, 2-norm %.3f; "
              "admissible %.4f < s < %.4f; 2-norm < 1 within +/-%.1f deg\n",
              t.model, t.scale, t.grid_half_width_deg, t.worst_energy_norm, t.worst_norm2, t.admissible_min,
              t.admissible_max, t.norm2_half_width_deg);
}
}  // namespace

namespace {
bool run_osftde_paper(const std::string& out_dir, osftde::sim::PaperScenarioOptions o, bool sweep,
                      double identity_nominal) {
  using namespace osftde;
  using namespace osftde::sim;
  namespace fs = std::filesystem;
  bool ok = true;

  const auto& exact = generated::paper_arm;
  const auto& alternating = generated::paper_arm_alternating_5pct;
  PaperNominalInertias nominal{{table_matrix<double, 3>(exact.nominal_inertia_inverse)},
                               {table_matrix<double, 3>(alternating.nominal_inertia_inverse)}};
  if (identity_nominal > 0.0) {
    nominal.exact_model.inverse = Mat<double, 3, 3>::Identity() / identity_nominal;
    nominal.alternating_model.inverse = nominal.exact_model.inverse;
    std::printf("OSFTDE rows use A_bar = %.4g I instead of the tool's A_bar\n", identity_nominal);
  }
  std::printf("OSFTDE paper scenario: 3-DOF planar arm (0.5 m, 1 kg uniform links), q0 = (30, 60, 30) deg,\n"
              "task 1 end-effector (x, y) held, task 2 orientation swing %.1f deg ((1-cos)^2 profile, %.1f s period),\n"
              "%.1f s settle then %.1f s scored, control %.0f Hz, plant RK4 x%d, kp = %.0f, kv = %.0f\n",
              o.swing_amplitude_deg, o.swing_period, o.settle_time, o.duration, 1.0 / o.period, o.substeps,
              o.kp_position, o.kv_position);
  describe(exact);
  describe(alternating);

  if (o.realtime) {
    sweep = false;
    hal::setup_realtime({}).print(stdout);
    std::signal(SIGUSR1, [](int) { hal::report_signal().store(true); });  // kill -USR1: timing report now
  }
  const auto rows = run_paper_table1(o, nominal, /*keep_rows=*/true);
  print_paper_table1(stdout, rows);
  print_loop_timing(stdout, rows, o.realtime);
  ok = cli::write_json_file((fs::path(out_dir) / "paper_table1.json").string(), paper_table1_json(rows));
  for (const auto& r : rows) {
    const std::string name = std::string(to_string(r.controller)) + "_" + to_string(r.model_error) + ".csv";
    ok = write_case_csv((fs::path(out_dir) / "paper_table1" / name).string(), r) && ok;
  }
  if (sweep) {
    // Beside the constant A_bar, OSFTDE with the configuration-scheduled one
    // (beyond the paper; cmake/paper_nominal_inertia.cmake's table).
    const auto s = run_amplitude_sweep(o, nominal, PaperModelError::params_5pct,
                                       {-60, -50, -40, -30, -20, -10, -5, 5, 10, 12.5, 15, 17.5, 20},
                                       &generated::paper_arm_alternating_5pct_schedule);
    print_amplitude_sweep(stdout, s, PaperModelError::params_5pct);
    ok = cli::write_json_file((fs::path(out_dir) / "paper_amplitude_sweep.json").string(),
                              amplitude_sweep_json(s, PaperModelError::params_5pct)) && ok;
  }
  std::printf("\nwrote %s/paper_table1.json, %s/paper_table1/*.csv\n", out_dir.c_str(), out_dir.c_str());
  return ok;
}

bool run_gauss_paper(const std::string& out_dir) {
  using namespace osftde::sim;
  namespace fs = std::filesystem;
  const GaussScenarioOptions o;
  std::printf("\nGauss-principle paper scenario: Franka Panda (7 DOF, Gaz et al. 2019 parameters) tool point on a "
              "figure eight in the y-z plane,\n%.2f m tall x %.2f m wide, 8 s and 4 s per cycle, %.1f s hold + %.1f s "
              "phase ramp, %d cycles scored; control %.0f Hz, plant RK4 x%d;\nK_P = %.0f, K_D = %.0f, null-space "
              "posture K_P0 = %.0f, K_D0 = %.0f toward the ready posture, u1 = u0 + C + G, same for all controllers;\n"
              "model error alternating_10pct: the controller's link masses and inertias x(1 + %.2f, 1 - %.2f, ...)\n",
              2 * o.height, o.width, o.settle_time, o.ramp_time, o.scored_cycles, 1.0 / o.period, o.substeps, o.kp,
              o.kd, o.kp0, o.kd0, o.relative_error, o.relative_error);
  const std::vector<GaussNominalInertia> nominal = gauss_nominal_inertias();
  const auto rows = run_gauss_table1(o, nominal, /*keep_rows=*/true);
  for (std::size_t i = 0; i < nominal.size(); ++i)
    std::printf("OSFTDE A_bar[%s]: s = %.4f x A_model(q_rest); worst energy norm over the +/-%.2f rad grid %.3f%s\n",
                i == 0 ? "none" : "alternating_10pct", nominal[i].scale,
                gauss_nominal_inertia_table(GaussModelError::none).grid_half_width_deg * osftde::kPi / 180.0,
                nominal[i].worst_energy_norm, nominal[i].admissible ? "" : " (NOT admissible)");
  print_gauss_table1(stdout, rows);
  bool ok = osftde::cli::write_json_file((fs::path(out_dir) / "gauss_table1.json").string(),
                                         gauss_table1_json(rows, o, nominal));
  for (const auto& r : rows) {
    for (const GaussCaseResult* c : {&r.slow, &r.fast}) {
      const std::string name = std::string(to_string(r.controller)) + "_" + to_string(r.model_error) +
                               (c == &r.slow ? "_slow" : "_fast") + ".csv";
      ok = write_gauss_case_csv((fs::path(out_dir) / "gauss_table1" / name).string(), *c) && ok;
    }
  }
  std::printf("\nwrote %s/gauss_table1.json, %s/gauss_table1/*.csv\n", out_dir.c_str(), out_dir.c_str());
  return ok;
}

// Beyond the paper: OSFTDE on larger figure eights (height and width x k, 4 s
// per cycle, exact model), with the constant A_bar and with the
// configuration-scheduled one (cmake/panda_nominal_inertia.cmake's table).
bool run_gauss_larger_eights(const std::string& out_dir) {
  using namespace osftde::sim;
  namespace fs = std::filesystem;
  const GaussNominalInertia constant = gauss_nominal_inertia(GaussModelError::none);
  GaussNominalInertia scheduled = constant;
  scheduled.schedule = &osftde::generated::panda_schedule;
  std::printf("\nOSFTDE on larger figure eights (4 s per cycle, exact model): constant vs scheduled A_bar "
              "(%d cells over joints 2 and 4)\n%6s %9s | %12s %12s %8s %6s | %12s %12s %8s %6s\n",
              scheduled.schedule->cell_count, "scale", "size[m]", "const RMS[m]", "const max[m]", "energy", "stop",
              "sched RMS[m]", "sched max[m]", "energy", "stop");
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (double k : {1.0, 2.0, 3.0, 4.0}) {
    GaussScenarioOptions o;
    o.height *= k;
    o.width *= k;
    const GaussCaseResult c = run_gauss_case(GaussScenarioController::osftde, GaussModelError::none, 4.0, o, constant, false);
    const GaussCaseResult s = run_gauss_case(GaussScenarioController::osftde, GaussModelError::none, 4.0, o, scheduled, false);
    std::printf("%6.1f %9.2f | %12.3e %12.3e %8.3f %6s | %12.3e %12.3e %8.3f %6s\n", k, 2 * o.height, c.rms_error_m,
                c.max_error_m, c.max_tde_energy_norm, c.safe_stop || c.faulted ? "yes" : "no", s.rms_error_m,
                s.max_error_m, s.max_tde_energy_norm, s.safe_stop || s.faulted ? "yes" : "no");
    auto result = [](const GaussCaseResult& r) {
      return nlohmann::ordered_json{{"rms_error_m", r.rms_error_m},
                                    {"max_error_m", r.max_error_m},
                                    {"max_tde_energy_norm", r.max_tde_energy_norm},
                                    {"safe_stop", r.safe_stop},
                                    {"faulted", r.faulted}};
    };
    rows.push_back({{"scale", k}, {"height_m", 2 * o.height}, {"width_m", o.width}, {"constant", result(c)},
                    {"scheduled", result(s)}});
  }
  const bool ok = osftde::cli::write_json_file((fs::path(out_dir) / "gauss_larger_eights.json").string(),
                                               {{"cycle_s", 4}, {"model_error", "none"}, {"rows", std::move(rows)}});
  std::printf("wrote %s/gauss_larger_eights.json\n", out_dir.c_str());
  return ok;
}

// Beyond both papers: contact on the Panda (press and slide, impedance
// fidelity; sim/contact_scenario.hpp), exact model and the figure eight's
// model error, every controller through the firmware's loop.
bool run_contact(const std::string& out_dir) {
  using namespace osftde::sim;
  namespace fs = std::filesystem;
  const ContactScenarioOptions o;
  const FidelityOptions fo;
  const std::vector<GaussNominalInertia> nominal = gauss_nominal_inertias();
  std::vector<ContactCaseResult> rows;
  std::vector<FidelityResult> fidelity;
  bool ok = true;
  for (GaussModelError e : {GaussModelError::none, GaussModelError::alternating_10pct}) {
    const GaussNominalInertia& n = nominal[e == GaussModelError::none ? 0 : 1];
    for (ContactController c : kContactControllers) {
      rows.push_back(run_press_and_slide(c, e, o, n, /*keep_rows=*/true));
      const std::string name = std::string(to_string(c)) + "_" + to_string(e) + ".csv";
      ok = write_contact_case_csv((fs::path(out_dir) / "contact" / name).string(), rows.back()) && ok;
      rows.back().rows.clear();
    }
    for (ContactController c : {ContactController::gauss_impedance, ContactController::osftde_impedance,
                                ContactController::osftde_impedance_unsensed})
      fidelity.push_back(run_impedance_fidelity(c, e, o, fo, n));
  }
  print_contact_table(stdout, rows, fidelity, o);
  // The Gauss paper's overactuated arm (Sec. III-A2; sim/overactuated_scenario.hpp).
  const OveractuatedOptions oo;
  const std::vector<OveractuatedCaseResult> over = run_overactuated_study(oo, /*keep_rows=*/true);
  print_overactuated_study(stdout, over);
  for (const auto& c : over)
    ok = write_overactuated_csv((fs::path(out_dir) / "contact" / ("overactuated_" + c.name + ".csv")).string(), c) && ok;
  nlohmann::ordered_json table = contact_json(rows, fidelity, o, fo);
  table["overactuated"] = overactuated_json(over, oo);
  ok = osftde::cli::write_json_file((fs::path(out_dir) / "contact_table.json").string(), table) && ok;
  std::printf("wrote %s/contact_table.json, %s/contact/*.csv\n", out_dir.c_str(), out_dir.c_str());
  return ok;
}

// The command line, declared in one place.
struct Options {
  std::string out_dir = "results";
  osftde::sim::PaperScenarioOptions paper;  // --duration, --amplitude, --realtime
  bool no_sweep = false;
  double identity_nominal = 0.0;  // --nominal-identity C (0: the tool's A_bar)
  bool no_gauss = false, gauss_only = false, no_contact = false, contact_only = false;
};

void declare_options(CLI::App& app, Options& o) {
  using osftde::cli::NonNegative;
  using osftde::cli::Positive;
  app.add_option("--out", o.out_dir, "directory of the JSON and CSV files");
  app.add_option("--duration", o.paper.duration, "OSFTDE paper: scored time after the settle [s]")->check(Positive);
  app.add_option("--amplitude", o.paper.swing_amplitude_deg, "OSFTDE paper: orientation swing amplitude [deg]");
  app.add_flag("--no-sweep", o.no_sweep, "leave out the amplitude sweep and the larger figure eights");
  app.add_option("--nominal-identity", o.identity_nominal,
                 "OSFTDE paper rows with A_bar = C * I [kg m^2] instead of the tool's (0: the tool's)")
      ->check(NonNegative);
  app.add_flag("--realtime", o.paper.realtime,
               "pace the loop on the wall clock (SCHED_FIFO, mlockall if permitted); skips the OSFTDE paper's sweep and contact");
  app.add_flag("--no-gauss", o.no_gauss, "leave out the Gauss paper's figure eights");
  app.add_flag("--gauss-only", o.gauss_only, "only the Gauss paper's figure eights (and the larger ones)");
  app.add_flag("--no-contact", o.no_contact, "leave out contact and the overactuated arm");
  app.add_flag("--contact-only", o.contact_only, "only contact and the overactuated arm");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace osftde;
  namespace fs = std::filesystem;
  Options opt;
  CLI::App app{"host_sim: the OSFTDE paper's and the Gauss paper's experiments, contact and the overactuated arm, "
               "through the firmware loop against the in-process plant",
               "host_sim"};
  cli::conventions(app);
  declare_options(app, opt);
  if (const int rc = cli::parse(app, argc, argv); rc >= 0) return rc;
  const bool paper = !opt.gauss_only && !opt.contact_only;
  const bool gauss = !opt.no_gauss && !opt.contact_only;
  const bool contact = !opt.gauss_only && !opt.no_contact;

  fs::create_directories(fs::path(opt.out_dir) / "paper_table1");
  fs::create_directories(fs::path(opt.out_dir) / "gauss_table1");
  fs::create_directories(fs::path(opt.out_dir) / "contact");
  bool ok = true;
  if (paper) ok = run_osftde_paper(opt.out_dir, opt.paper, !opt.no_sweep, opt.identity_nominal);
  if (gauss) ok = run_gauss_paper(opt.out_dir) && ok;
  if (gauss && !opt.no_sweep) ok = run_gauss_larger_eights(opt.out_dir) && ok;
  if (contact && !opt.paper.realtime) ok = run_contact(opt.out_dir) && ok;
  return ok ? 0 : 1;
}
