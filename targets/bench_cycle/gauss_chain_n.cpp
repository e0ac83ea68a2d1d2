// The Gauss-principle cases of the BENCH_N-link chain: gauss_m2, gauss_m1,
// gauss_identity, gauss_torque_limit x {EE position; EE position +
// orientation, stacked into one 3-row task}, null-space posture u0 on.
// One controller type per task stack serves all four metrics (a Config field).
// CMake compiles this file once per N (2..12) with -DBENCH_N=N.
#include "chain_case.hpp"

#ifndef BENCH_N
#error "compile with -DBENCH_N=<number of links>"
#endif

namespace bench {

template <int N>
void add_gauss_chain_cases(CaseList& out) {
  using osftde::EndEffectorOrientationTask;
  using osftde::EndEffectorPositionTask;
  auto point = std::make_shared<const ChainPoint<N>>();
  auto add_k = [&](auto kind_constant) {
    constexpr Kind K = decltype(kind_constant)::value;
    out.push_back(std::make_unique<ChainCase<K, N, EndEffectorPositionTask>>(point));
    out.push_back(std::make_unique<ChainCase<K, N, EndEffectorPositionTask, EndEffectorOrientationTask>>(point));
  };
  add_k(std::integral_constant<Kind, Kind::gauss_m2>{});
  add_k(std::integral_constant<Kind, Kind::gauss_m1>{});
  add_k(std::integral_constant<Kind, Kind::gauss_identity>{});
  add_k(std::integral_constant<Kind, Kind::gauss_torque_limit>{});
}

template void add_gauss_chain_cases<BENCH_N>(CaseList&);

}  // namespace bench
