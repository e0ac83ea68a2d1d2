// OSFTDE under real sensing and friction, on the paper's 3-DOF case: the
// README's two tables (sim/sensing_study.hpp defines the runs and metrics).
//
//   sensing_study [--out DIR] [--duration S]
//
// Table 1: torque noise and tracking error versus the scale of A_bar (x the
// tool's) and the cutoff of the estimate's filter Q, with the drives'
// measurement (sim/drive_sensing.hpp). Table 2: stick-slip joint friction in
// the plant and the correcting element of osftde.hpp. Writes
// DIR/sensing_study.json; prints both tables as Markdown.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli.hpp"
#include "json_file.hpp"
#include "osftde/sim/sensing_study.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct.hpp"

namespace {
using namespace osftde;
using namespace osftde::sim;

void print_row(std::FILE* out, const SensingStudyRow& r, bool friction_table) {
  if (friction_table)
    std::fprintf(out, "| %s | %s | %s | %.3e | %.3e | %.3e | %.4f | %.3f | %d |%s\n", r.sensing.c_str(),
                 r.friction.c_str(), r.correction.c_str(), r.max_ee_deviation, r.rms_ee_deviation, r.event_deviation,
                 r.max_orientation_error_deg,
                 r.torque_noise, r.events, r.faulted ? " fault" : "");
  else
    std::fprintf(out, "| %s | %.1f | %s | %.3e | %.3e | %.4f | %.4f |%s\n", r.sensing.c_str(), r.a_bar_scale,
                 r.filter_cutoff > 0 ? (std::to_string(int(r.filter_cutoff)) + " Hz").c_str() : "off",
                 r.max_ee_deviation, r.rms_ee_deviation, r.max_orientation_error_deg, r.torque_noise,
                 r.faulted ? " fault" : "");
}

nlohmann::ordered_json json_rows(const std::vector<SensingStudyRow>& rows) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const SensingStudyRow& r : rows)
    out.push_back({{"sensing", r.sensing},
                   {"friction", r.friction},
                   {"correction", r.correction},
                   {"a_bar_scale", r.a_bar_scale},
                   {"filter_cutoff_hz", r.filter_cutoff},
                   {"max_ee_deviation_m", r.max_ee_deviation},
                   {"max_orientation_error_deg", r.max_orientation_error_deg},
                   {"torque_noise_rms_nm", r.torque_noise},
                   {"rms_ee_deviation_m", r.rms_ee_deviation},
                   {"event_ee_deviation_m", r.event_deviation},
                   {"events", r.events},
                   {"faulted", r.faulted}});
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  std::string out_dir = "results";
  PaperScenarioOptions base;
  CLI::App app{"sensing_study: OSFTDE under real sensing and friction on the paper's 3-DOF case (two tables)",
               "sensing_study"};
  cli::conventions(app);
  app.add_option("--out", out_dir, "directory of sensing_study.json");
  app.add_option("--duration", base.duration, "scored time after the settle [s]")->check(cli::Positive);
  if (const int rc = cli::parse(app, argc, argv); rc >= 0) return rc;
  const NominalInertia tool{table_matrix<double, 3>(generated::paper_arm_alternating_5pct.nominal_inertia_inverse)};
  const std::vector<SensingStudyRow> t1 = sensing_filter_table(base, tool);
  const std::vector<SensingStudyRow> t2 = friction_table(base, tool);

  std::printf("Table 1 (params_5pct, A_bar = scale x the tool's; torque noise = RMS of tau[k] - tau[k-1])\n\n");
  std::printf("| sensing | A_bar scale | Q cutoff | max EE deviation [m] | RMS EE deviation [m] | max orientation error [deg] | torque noise [N m] |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto& r : t1) print_row(stdout, r, false);
  std::printf("\nTable 2 (params_5pct, tool's A_bar; events = velocity reversals, starts and stops of any joint; "
              "at events = max EE deviation within +/- 25 ms of one)\n\n");
  std::printf("| sensing | friction | correction | max EE deviation [m] | RMS EE deviation [m] | at events [m] | "
              "max orientation error [deg] | torque noise [N m] | events |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : t2) print_row(stdout, r, true);

  std::filesystem::create_directories(out_dir);
  const std::string path = (std::filesystem::path(out_dir) / "sensing_study.json").string();
  const nlohmann::ordered_json doc = {
      {"model_error", "params_5pct"}, {"sensing_filter", json_rows(t1)}, {"friction", json_rows(t2)}};
  if (!cli::write_json_file(path, doc)) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    return 1;
  }
  std::printf("\nwrote %s\n", path.c_str());
  return 0;
}
