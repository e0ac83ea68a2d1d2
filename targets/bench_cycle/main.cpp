// bench_cycle: cost of one control step() of OSFTDE, the OSF, the
// pseudo-inverse controller and the Gauss-principle controllers on planar
// chains of n = 2, 3, 5, 7, 12 joints with k = 1..3 tasks and on the 7-DOF
// Panda: time per step (median, p99, max), FLOPs counted exactly on a counting
// scalar, beside the OSFTDE paper's Table II; and the same OSF law on DART
// (osf_dart) and on Orocos KDL (osf_kdl) when they were found. Wiring only:
// see cases.hpp, robot_cases.cpp, peer_osf.hpp and harness.cpp.
#include "harness.hpp"

namespace {

template <typename Robot>
void add_robot(bench::CaseList& timed, bench::CaseList& counted) {
  bench::add_cases<double, Robot>(timed);
  bench::add_gauss_cases<double, Robot>(timed);
  bench::add_cases<bench::Counted, Robot>(counted);
  bench::add_gauss_cases<bench::Counted, Robot>(counted);
}

}  // namespace

int main(int argc, char** argv) {
  bench::Options options;
  if (const int rc = bench::parse_options(argc, argv, options); rc >= 0) return rc;
  bench::CaseList timed, counted;
  add_robot<bench::PlanarChainRobot<2>>(timed, counted);
  add_robot<bench::PlanarChainRobot<3>>(timed, counted);
  add_robot<bench::PlanarChainRobot<5>>(timed, counted);
  add_robot<bench::PlanarChainRobot<7>>(timed, counted);
  add_robot<bench::PlanarChainRobot<12>>(timed, counted);
  add_robot<bench::PandaRobot>(timed, counted);
#ifdef OSFTDE_BENCH_HAVE_DART
  options.peers.emplace_back(bench::Kind::osf_dart, bench::add_dart_cases(timed));
#else
  options.peers.emplace_back(bench::Kind::osf_dart, "not built: DART was not found when CMake configured "
                                                    "(apt-get install libdart-dev, then reconfigure)");
#endif
#ifdef OSFTDE_BENCH_HAVE_KDL
  options.peers.emplace_back(bench::Kind::osf_kdl, bench::add_kdl_cases(timed));
#else
  options.peers.emplace_back(bench::Kind::osf_kdl, "not built: Orocos KDL was not found when CMake configured "
                                                   "(apt-get install liborocos-kdl-dev, then reconfigure)");
#endif
  return options.callgrind ? bench::run_callgrind(options, timed) : bench::run_benchmark(options, timed, counted);
}
