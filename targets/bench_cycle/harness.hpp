// The benchmark harness: options, the timed runs, statistics, FLOP counts next
// to the paper's Table II, the callgrind mode and the JSON report.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "bench.hpp"

namespace bench {

struct Options {
  std::size_t steps = 100000;          // timed steps per configuration
  std::size_t warmup = 5000;           // steps run before timing
  std::size_t block = 1000;            // interleaving block (the controllers of one (robot, n, k) alternate)
  std::size_t count_steps = 1024;      // steps the FLOP count is averaged over (the whole table)
  std::size_t callgrind_steps = 1000;  // instrumented steps per configuration
  bool callgrind = false;
  std::string out_dir = "results";
  std::string hil_timing;  // --hil-timing FILE: rows of tests/hil/hil_timing.sh, copied into the JSON
  std::vector<std::string> only;  // "controller:n:k", '*' or empty = any
  // What main.cpp says about each peer (osf_dart, osf_kdl): built or not, model check.
  std::vector<std::pair<Kind, std::string>> peers;
};

// The command line (CLI11): -1 to go on, else the exit code (0 after --help,
// 2 on a usage error).
int parse_options(int argc, char** argv, Options& options);

// timed: the double rows and the peers; counted: the counting-scalar twins
// (matched to the timed rows by label).
int run_benchmark(const Options& options, const CaseList& timed, const CaseList& counted);
int run_callgrind(const Options& options, const CaseList& timed);

}  // namespace bench
