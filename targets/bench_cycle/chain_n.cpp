// The cases of the BENCH_N-link chain. CMake compiles this file once per N
// (2..12) with -DBENCH_N=N, so each translation unit instantiates 18
// controllers (3 kinds x 3 task stacks x {double, counting scalar}) and the
// compiler's memory stays bounded.
#include "chain_case.hpp"

#ifndef BENCH_N
#error "compile with -DBENCH_N=<number of links>"
#endif

namespace bench {
template void add_chain_cases<BENCH_N>(CaseList&);
}  // namespace bench
