// FLOP counting of the BENCH_N-link chain's Gauss-principle cases on the
// counting scalar (see gauss_chain_n.cpp). Compiled once per N, without optimisation.
#include "chain_count.hpp"

#ifndef BENCH_N
#error "compile with -DBENCH_N=<number of links>"
#endif

namespace bench {

using osftde::EndEffectorOrientationTask;
using osftde::EndEffectorPositionTask;

#define BENCH_COUNT_INSTANCES(KIND)                                                                      \
  template OpStats count_chain_ops<KIND, BENCH_N, EndEffectorPositionTask>(                              \
      const ChainPoint<BENCH_N>&, std::size_t, std::size_t, std::vector<double>&);                       \
  template OpStats count_chain_ops<KIND, BENCH_N, EndEffectorPositionTask, EndEffectorOrientationTask>(  \
      const ChainPoint<BENCH_N>&, std::size_t, std::size_t, std::vector<double>&);

BENCH_COUNT_INSTANCES(Kind::gauss_m2)
BENCH_COUNT_INSTANCES(Kind::gauss_m1)
BENCH_COUNT_INSTANCES(Kind::gauss_identity)
BENCH_COUNT_INSTANCES(Kind::gauss_torque_limit)

#undef BENCH_COUNT_INSTANCES

}  // namespace bench
