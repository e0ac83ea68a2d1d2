// Runs the whole Table I experiment and writes its results: the printed table
// (ours beside the paper's), the document of results/paper_table1.json, one
// CSV per run, and the amplitude sweep that shows where a constant A_bar stops
// working (results/paper_amplitude_sweep.json).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "osftde/sim/paper_scenario.hpp"

namespace osftde::sim {

struct PaperNominalInertias {
  NominalInertia exact_model;        // A_bar from the tool on the exact model (none, payload_5pct)
  NominalInertia alternating_model;  // A_bar from the tool on the +5/-5/+5 % model (inertia_5pct, params_5pct)
};

// The A_bar of a row: the alternating model's for the inertia and parameter errors, else the exact model's.
const NominalInertia& nominal_for(PaperModelError e, const PaperNominalInertias& n);

// The eight rows of Table I in the order.
std::vector<PaperCaseResult> run_paper_table1(const PaperScenarioOptions& o, const PaperNominalInertias& nominal,
                                              bool keep_rows);

void print_paper_table1(std::FILE* out, const std::vector<PaperCaseResult>& rows);
// Loop counters of every run; with realtime pacing also wake-up latency and
// control-task compute time (cyclictest style).
void print_loop_timing(std::FILE* out, const std::vector<PaperCaseResult>& rows, bool realtime);
// results/paper_table1.json: {"rows": [{controller, model_error, max_ee_deviation_m,
// max_orientation_error_deg, faulted}, ...]}; a diverged run's numbers are null.
nlohmann::ordered_json paper_table1_json(const std::vector<PaperCaseResult>& rows);
bool write_case_csv(const std::string& path, const PaperCaseResult& r);

struct SweepPoint {
  double amplitude_deg;
  PaperCaseResult osf, osftde;
  // With a schedule: OSFTDE with the configuration-scheduled A_bar (beyond the paper).
  bool scheduled = false;
  PaperCaseResult osftde_scheduled{};
};
// OSF and OSFTDE (constant A_bar) at each amplitude; with `schedule` also
// OSFTDE with that scheduled A_bar (for the model of error e).
std::vector<SweepPoint> run_amplitude_sweep(const PaperScenarioOptions& o, const PaperNominalInertias& nominal,
                                            PaperModelError e, const std::vector<double>& amplitudes_deg,
                                            const NominalInertiaSchedule<3>* schedule = nullptr);
void print_amplitude_sweep(std::FILE* out, const std::vector<SweepPoint>& sweep, PaperModelError e);
// results/paper_amplitude_sweep.json: {"model_error", "points": [...]}.
nlohmann::ordered_json amplitude_sweep_json(const std::vector<SweepPoint>& sweep, PaperModelError e);

}  // namespace osftde::sim
