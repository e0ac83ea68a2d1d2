#include "osftde/sim/paper_report.hpp"
#include "osftde/sim/csv.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

namespace osftde::sim {

const NominalInertia& nominal_for(PaperModelError e, const PaperNominalInertias& n) {
  return (e == PaperModelError::inertia_5pct || e == PaperModelError::params_5pct) ? n.alternating_model
                                                                                   : n.exact_model;
}

std::vector<PaperCaseResult> run_paper_table1(const PaperScenarioOptions& o, const PaperNominalInertias& nominal,
                                              bool keep_rows) {
  using C = PaperController;
  using E = PaperModelError;
  const std::pair<C, E> cases[] = {{C::pseudo_inverse, E::none}, {C::osf, E::none},
                                   {C::osftde, E::none},         {C::osf, E::inertia_5pct},
                                   {C::osftde, E::inertia_5pct}, {C::osf, E::params_5pct},
                                   {C::osftde, E::params_5pct},  {C::osf, E::payload_5pct},
                                   {C::osftde, E::payload_5pct}};
  std::vector<PaperCaseResult> out;
  for (const auto& [c, e] : cases) out.push_back(run_paper_case(c, e, o, nominal_for(e, nominal), keep_rows));
  return out;
}

void print_paper_table1(std::FILE* f, const std::vector<PaperCaseResult>& rows) {
  std::fprintf(f, "\nTable I (OSFTDE paper): max end-effector deviation and max orientation tracking error\n");
  std::fprintf(f, "%-15s %-13s | %14s %14s | %12s %12s\n", "controller", "model_error", "ours dev [m]",
               "ours ori [deg]", "paper [m]", "paper [deg]");
  std::fprintf(f, "%.*s\n", 92, "--------------------------------------------------------------------------------------------");
  for (const auto& r : rows) {
    const char* pm = "";
    const char* pd = "";
    // The paper's Table I gives only the 5 % inertia-error rows.
    if (r.model_error == PaperModelError::inertia_5pct && r.controller == PaperController::osf) pm = "0.0110", pd = "0.0067";
    if (r.model_error == PaperModelError::inertia_5pct && r.controller == PaperController::osftde) pm = "0.0019", pd = "0.0010";
    std::fprintf(f, "%-15s %-13s | %14.3e %14.3e | %12s %12s%s\n", to_string(r.controller), to_string(r.model_error),
                 r.max_ee_deviation_m, r.max_orientation_error_deg, pm, pd, r.faulted ? "  (FAULT)" : "");
  }
}

void print_loop_timing(std::FILE* f, const std::vector<PaperCaseResult>& rows, bool realtime) {
  std::uint64_t ticks = 0, overruns = 0, skipped = 0;
  bool stopped = false;
  for (const auto& r : rows) {
    ticks += r.loop.ticks_run;
    overruns += r.loop.overruns;
    skipped += r.loop.ticks_skipped;
    stopped = stopped || r.safe_stop;
  }
  std::fprintf(f, "\nfirmware loop (%s): %llu ticks, %llu overruns, %llu skipped, safe stop: %s\n",
               realtime ? "wall-clock paced" : "simulated time", static_cast<unsigned long long>(ticks),
               static_cast<unsigned long long>(overruns), static_cast<unsigned long long>(skipped),
               stopped ? "YES" : "no");
  if (!realtime) return;
  for (const auto& r : rows) {
    std::fprintf(f, "%s / %s\n", to_string(r.controller), to_string(r.model_error));
    r.wakeup_latency.print_summary(f, "  wake-up");
    r.control_compute.print_summary(f, "  control");
  }
}

// JSON has no infinity or NaN: nlohmann writes a diverged run's numbers as null.
nlohmann::ordered_json paper_table1_json(const std::vector<PaperCaseResult>& rows) {
  nlohmann::ordered_json out_rows = nlohmann::ordered_json::array();
  for (const auto& r : rows)
    out_rows.push_back({{"controller", to_string(r.controller)},
                        {"model_error", to_string(r.model_error)},
                        {"max_ee_deviation_m", r.max_ee_deviation_m},
                        {"max_orientation_error_deg", r.max_orientation_error_deg},
                        {"faulted", r.faulted}});
  return {{"rows", std::move(out_rows)}};
}

bool write_case_csv(const std::string& path, const PaperCaseResult& r) {
  return write_rows_csv(path, PaperCaseResult::columns(), r.rows, 10);
}

std::vector<SweepPoint> run_amplitude_sweep(const PaperScenarioOptions& base, const PaperNominalInertias& nominal,
                                            PaperModelError e, const std::vector<double>& amplitudes_deg,
                                            const NominalInertiaSchedule<3>* schedule) {
  std::vector<SweepPoint> out;
  for (double a : amplitudes_deg) {
    PaperScenarioOptions o = base;
    o.swing_amplitude_deg = a;
    SweepPoint p{a, run_paper_case(PaperController::osf, e, o, nominal_for(e, nominal), false),
                 run_paper_case(PaperController::osftde, e, o, nominal_for(e, nominal), false)};
    if (schedule) {
      NominalInertia scheduled = nominal_for(e, nominal);
      scheduled.schedule = schedule;
      p.scheduled = true;
      p.osftde_scheduled = run_paper_case(PaperController::osftde, e, o, scheduled, false);
    }
    out.push_back(std::move(p));
  }
  return out;
}

void print_amplitude_sweep(std::FILE* f, const std::vector<SweepPoint>& sweep, PaperModelError e) {
  std::fprintf(f, "\nWhere a constant A_bar stops working: orientation swing amplitude sweep (%s)\n", to_string(e));
  std::fprintf(f, "(TDE condition: max along the flown path of ||I - A(q)^-1 A_bar|| in the energy norm / 2-norm)\n");
  const bool scheduled = !sweep.empty() && sweep.front().scheduled;
  std::fprintf(f, "%10s | %12s %12s | %12s %12s | %8s %8s", "swing[deg]", "OSF dev[m]", "OSF ori[deg]",
               "TDE dev[m]", "TDE ori[deg]", "energy", "2-norm");
  if (scheduled) std::fprintf(f, " | %12s %12s %8s", "sched dev[m]", "sched ori", "energy");
  std::fprintf(f, "\n");
  for (const auto& p : sweep) {
    std::fprintf(f, "%10.1f | %12.3e %12.3e | %12.3e %12.3e | %8.3f %8.3f", p.amplitude_deg,
                 p.osf.max_ee_deviation_m, p.osf.max_orientation_error_deg, p.osftde.max_ee_deviation_m,
                 p.osftde.max_orientation_error_deg, p.osftde.max_tde_energy_norm, p.osftde.max_tde_norm2);
    if (p.scheduled)
      std::fprintf(f, " | %12.3e %12.3e %8.3f", p.osftde_scheduled.max_ee_deviation_m,
                   p.osftde_scheduled.max_orientation_error_deg, p.osftde_scheduled.max_tde_energy_norm);
    std::fprintf(f, "\n");
  }
}

nlohmann::ordered_json amplitude_sweep_json(const std::vector<SweepPoint>& sweep, PaperModelError e) {
  nlohmann::ordered_json points = nlohmann::ordered_json::array();
  for (const auto& p : sweep) {
    nlohmann::ordered_json q = {{"swing_amplitude_deg", p.amplitude_deg},
                                {"osf_max_ee_deviation_m", p.osf.max_ee_deviation_m},
                                {"osf_max_orientation_error_deg", p.osf.max_orientation_error_deg},
                                {"osftde_max_ee_deviation_m", p.osftde.max_ee_deviation_m},
                                {"osftde_max_orientation_error_deg", p.osftde.max_orientation_error_deg},
                                {"max_tde_energy_norm", p.osftde.max_tde_energy_norm},
                                {"max_tde_norm2", p.osftde.max_tde_norm2}};
    if (p.scheduled) {
      q["osftde_scheduled_max_ee_deviation_m"] = p.osftde_scheduled.max_ee_deviation_m;
      q["osftde_scheduled_max_orientation_error_deg"] = p.osftde_scheduled.max_orientation_error_deg;
      q["osftde_scheduled_max_tde_energy_norm"] = p.osftde_scheduled.max_tde_energy_norm;
      q["osftde_scheduled_faulted"] = p.osftde_scheduled.faulted;
    }
    points.push_back(std::move(q));
  }
  return {{"model_error", to_string(e)}, {"points", std::move(points)}};
}

}  // namespace osftde::sim
