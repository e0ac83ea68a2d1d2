// The benchmark harness: options, the timed runs, statistics, FLOP counts next
// to the paper's Table II, the callgrind mode and the JSON report.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "bench_case.hpp"

namespace bench {

struct Options {
  std::size_t steps = 100000;          // timed steps per configuration
  std::size_t warmup = 5000;           // untimed-for-the-result steps before
  std::size_t block = 1000;            // interleaving block (the controllers of one (n, k) alternate)
  std::size_t count_steps = kCountSteps;  // steps the FLOP count is averaged over
  std::size_t callgrind_steps = 1000;  // instrumented steps per configuration
  bool callgrind = false;
  bool steps_given = false;
  std::string out_dir = "results";
  std::vector<std::string> only;       // "controller:n:k", '*' or empty = any
  std::string dart_peer;               // what main.cpp says about the osf_dart rows (built, model check)
  static constexpr std::size_t kCountSteps = 1024;
};

// Returns 0 on success, 1 on a usage error, 2 after --help.
int parse_options(int argc, char** argv, Options& options);
bool selected(const Options& options, const CaseInfo& info);

// Table II of the OSFTDE paper (FLOPs of one control-torque evaluation; all k
// tasks of m DOFs, n joints).
double table2_osf(double n, double k, double m);
double table2_osftde(double n, double k, double m);

int run_benchmark(const Options& options, CaseList& cases);
int run_callgrind(const Options& options, CaseList& cases);

}  // namespace bench
