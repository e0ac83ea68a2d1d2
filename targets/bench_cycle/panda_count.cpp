// FLOP counting of the Panda cases on the counting scalar: a fresh controller
// on SpatialChain<Counted, 7> runs the same table as the timed one (as
// chain_count.hpp for the planar chains). Compiled without optimisation.
#include <algorithm>
#include <vector>

#include "panda_setup.hpp"

namespace bench {

template <Kind K, bool Behaviour, typename... Tasks>
OpStats count_panda_ops(const PandaPoint& point, std::size_t warmup, std::size_t steps, std::vector<double>& torques) {
  auto counted = make_panda_controller<K, Behaviour, Counted, Tasks...>(point);
  const auto refs = make_panda_references<Counted, Tasks...>(point);
  std::vector<osftde::JointMeasurement<Counted, 7>> table(kTableSize);
  for (std::size_t s = 0; s < kTableSize; ++s) {
    table[s].q = point.table[s].q.template cast<Counted>();
    table[s].qd = point.table[s].qd.template cast<Counted>();
  }
  OpStats stats;
  stats.flops_min = ~std::uint64_t(0);
  for (std::size_t s = 0; s < warmup + steps; ++s) {
    const std::size_t i = s & (kTableSize - 1);
    const OpCounts before = g_ops;
    const auto out = counted->step(table[i], refs);
    const OpCounts used = g_ops - before;
    if (s < warmup) continue;  // the first step has no time-delay history
    ++stats.steps;
    stats.total += used;
    stats.flops_min = std::min(stats.flops_min, used.flops());
    stats.flops_max = std::max(stats.flops_max, used.flops());
    if (out.status == osftde::StepStatus::singular_task) ++stats.singular_steps;
    for (int j = 0; j < 7; ++j) torques.push_back(out.torque(j).value());
  }
  return stats;
}

using osftde::JointPostureTask;
using osftde::ToolOrientationTask;
using osftde::ToolPositionTask;

#define BENCH_PANDA_COUNT(KIND, BEHAVIOUR, ...)                                                          \
  template OpStats count_panda_ops<KIND, BEHAVIOUR, __VA_ARGS__>(const PandaPoint&, std::size_t, std::size_t, \
                                                                 std::vector<double>&);
#define BENCH_PANDA_COUNT_K(KIND)                                                    \
  BENCH_PANDA_COUNT(KIND, false, ToolPositionTask)                                   \
  BENCH_PANDA_COUNT(KIND, false, ToolPositionTask, ToolOrientationTask)              \
  BENCH_PANDA_COUNT(KIND, false, ToolPositionTask, ToolOrientationTask, JointPostureTask<7>)
#define BENCH_PANDA_COUNT_GAUSS(KIND)                 \
  BENCH_PANDA_COUNT(KIND, true, ToolPositionTask) \
  BENCH_PANDA_COUNT(KIND, true, ToolPositionTask, ToolOrientationTask)

BENCH_PANDA_COUNT_K(Kind::osftde)
BENCH_PANDA_COUNT_K(Kind::osf)
BENCH_PANDA_COUNT_K(Kind::pseudo_inverse)
BENCH_PANDA_COUNT(Kind::osftde, true, ToolPositionTask, ToolOrientationTask)
BENCH_PANDA_COUNT(Kind::osf, true, ToolPositionTask, ToolOrientationTask)
BENCH_PANDA_COUNT_GAUSS(Kind::gauss_m2)
BENCH_PANDA_COUNT_GAUSS(Kind::gauss_m1)
BENCH_PANDA_COUNT_GAUSS(Kind::gauss_identity)
BENCH_PANDA_COUNT_GAUSS(Kind::gauss_torque_limit)

}  // namespace bench
