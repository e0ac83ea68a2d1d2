// The Cortex-M7 image's run against the host's (label target):
//   m7_compare M7_LOG [--tolerance REL]
// runs the same case on the host, sim::run_paper_case(osftde, none) (the
// Table I row, through the same loop: sim/paper_case.hpp), reads the exact
// bits the image printed ("exact ..." line of its semihosting output) and
// prints, per quantity, both values, the relative difference and the distance
// in units in the last place; fails if a relative difference exceeds the
// tolerance (default 1e-9, README "Cortex-M7 image" says why).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "osftde/sim/paper_scenario.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"

namespace {

double from_bits(const std::string& hex) {
  const std::uint64_t bits = std::strtoull(hex.c_str(), nullptr, 16);
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

std::int64_t ordered(double v) {
  std::int64_t i;
  std::memcpy(&i, &v, sizeof i);
  return i < 0 ? INT64_MIN - i : i;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace osftde;
  if (argc < 2) {
    std::fprintf(stderr, "usage: m7_compare M7_LOG [--tolerance REL]\n");
    return 2;
  }
  double tolerance = 1e-9;
  for (int i = 2; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--tolerance") == 0) tolerance = std::atof(argv[i + 1]);

  std::ifstream log(argv[1]);
  std::string line, exact;
  while (std::getline(log, line))
    if (line.rfind("exact ", 0) == 0) exact = line;
  if (exact.empty()) {
    std::fprintf(stderr, "m7_compare: no 'exact' line in %s\n", argv[1]);
    return 1;
  }
  std::map<std::string, std::vector<double>> m7;
  {
    std::istringstream in(exact.substr(6));
    std::string tok, name;
    while (in >> tok) {
      if (tok.rfind("0x", 0) == 0) m7[name].push_back(from_bits(tok));
      else name = tok;
    }
  }

  const sim::PaperScenarioOptions o;
  const sim::NominalInertia nominal{table_matrix<double, 3>(generated::paper_arm.nominal_inertia_inverse)};
  const sim::PaperCaseResult r =
      sim::run_paper_case(sim::PaperController::osftde, sim::PaperModelError::none, o, nominal, /*keep_rows=*/true);
  double tau_abs_sum = 0.0;
  for (const auto& row : r.rows) tau_abs_sum += Vec<double, 3>(row[7], row[8], row[9]).cwiseAbs().sum();
  const auto& last = r.rows.back();
  std::map<std::string, std::vector<double>> host{
      {"max_ee_deviation_m", {r.max_ee_deviation_m}},
      {"max_orientation_error_deg", {r.max_orientation_error_deg}},
      {"max_tde_energy_norm", {r.max_tde_energy_norm}},
      {"max_tde_norm2", {r.max_tde_norm2}},
      {"q_end", {last[1], last[2], last[3]}},
      {"qd_end", {last[4], last[5], last[6]}},
      {"tau_end", {last[7], last[8], last[9]}},
      {"tau_abs_sum", {tau_abs_sum}},
  };

  std::printf("host: %zu cycles, faulted %s, safe stop %s\n", r.rows.size(), r.faulted ? "yes" : "no",
              r.safe_stop ? "yes" : "no");
  std::printf("%-26s %3s %24s %24s %10s %8s\n", "quantity", "i", "Cortex-M7", "host", "rel. diff", "ulps");
  bool ok = !r.faulted && !r.safe_stop;
  double worst = 0.0;
  for (const auto& [name, h] : host) {
    const auto it = m7.find(name);
    if (it == m7.end() || it->second.size() != h.size()) {
      std::printf("%-26s missing in the image's output\n", name.c_str());
      ok = false;
      continue;
    }
    for (std::size_t i = 0; i < h.size(); ++i) {
      const double a = it->second[i], b = h[i];
      const double rel = b == 0.0 ? std::abs(a) : std::abs(a - b) / std::abs(b);
      const long long ulps = std::llabs(ordered(a) - ordered(b));
      worst = std::max(worst, rel);
      if (!(rel <= tolerance)) ok = false;
      std::printf("%-26s %3zu %24.17g %24.17g %10.2e %8lld\n", name.c_str(), i, a, b, rel, ulps);
    }
  }
  std::printf("largest relative difference %.3e, tolerance %.1e: %s\n", worst, tolerance, ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}
