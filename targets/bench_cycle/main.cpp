// bench_cycle: cost of one control step() of OSFTDE, OSF, the pseudo-inverse
// controller and the Gauss-principle controllers on planar chains of n = 2..12
// joints with k = 1..3 tasks and on the 7-DOF Panda: time per step (median,
// p99, max), FLOPs counted exactly on a counting scalar, beside the OSFTDE
// paper's Table II; when DART was found, the OSF law on DART beside them
// (osf_dart). Wiring only; see harness.hpp, chain_case.hpp, gauss_chain_n.cpp,
// panda_case.cpp and dart_panda_case.cpp.
#include "harness.hpp"

int main(int argc, char** argv) {
  bench::Options options;
  if (const int rc = bench::parse_options(argc, argv, options)) return rc == 2 ? 0 : rc;
  bench::CaseList cases;
  bench::add_chain_cases<2>(cases);
  bench::add_chain_cases<3>(cases);
  bench::add_chain_cases<4>(cases);
  bench::add_chain_cases<5>(cases);
  bench::add_chain_cases<6>(cases);
  bench::add_chain_cases<7>(cases);
  bench::add_chain_cases<8>(cases);
  bench::add_chain_cases<9>(cases);
  bench::add_chain_cases<10>(cases);
  bench::add_chain_cases<11>(cases);
  bench::add_chain_cases<12>(cases);
  bench::add_gauss_chain_cases<2>(cases);
  bench::add_gauss_chain_cases<3>(cases);
  bench::add_gauss_chain_cases<4>(cases);
  bench::add_gauss_chain_cases<5>(cases);
  bench::add_gauss_chain_cases<6>(cases);
  bench::add_gauss_chain_cases<7>(cases);
  bench::add_gauss_chain_cases<8>(cases);
  bench::add_gauss_chain_cases<9>(cases);
  bench::add_gauss_chain_cases<10>(cases);
  bench::add_gauss_chain_cases<11>(cases);
  bench::add_gauss_chain_cases<12>(cases);
  bench::add_panda_cases(cases);
#ifdef OSFTDE_BENCH_HAVE_DART
  options.dart_peer = bench::add_dart_panda_cases(cases);
#else
  options.dart_peer = "not built: DART was not found when CMake configured (apt-get install libdart-dev, then reconfigure)";
#endif
  return options.callgrind ? bench::run_callgrind(options, cases) : bench::run_benchmark(options, cases);
}
