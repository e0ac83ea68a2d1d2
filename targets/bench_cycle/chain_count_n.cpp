// FLOP counting of the BENCH_N-link chain's 9 cases on the counting scalar.
// CMake compiles this file once per N (2..12) with -DBENCH_N=N, without optimisation.
#include "chain_count.hpp"

#ifndef BENCH_N
#error "compile with -DBENCH_N=<number of links>"
#endif

namespace bench {

using osftde::EndEffectorOrientationTask;
using osftde::EndEffectorPositionTask;
using osftde::JointPostureTask;

#define BENCH_COUNT_INSTANCES(KIND)                                                                      \
  template OpStats count_chain_ops<KIND, BENCH_N, EndEffectorPositionTask>(                              \
      const ChainPoint<BENCH_N>&, std::size_t, std::size_t, std::vector<double>&);                       \
  template OpStats count_chain_ops<KIND, BENCH_N, EndEffectorPositionTask, EndEffectorOrientationTask>(  \
      const ChainPoint<BENCH_N>&, std::size_t, std::size_t, std::vector<double>&);                       \
  template OpStats count_chain_ops<KIND, BENCH_N, EndEffectorPositionTask, EndEffectorOrientationTask,   \
                                   JointPostureTask<BENCH_N>>(const ChainPoint<BENCH_N>&, std::size_t,   \
                                                              std::size_t, std::vector<double>&);

BENCH_COUNT_INSTANCES(Kind::osftde)
BENCH_COUNT_INSTANCES(Kind::osf)
BENCH_COUNT_INSTANCES(Kind::pseudo_inverse)

#undef BENCH_COUNT_INSTANCES

}  // namespace bench
