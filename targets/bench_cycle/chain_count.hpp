// FLOP count of one step() of a controller on the counting scalar: a fresh
// controller on PlanarChain<Counted, N> runs the same table as the timed one.
// The torques it computed are returned, for the caller to compare with a
// fresh double controller (a cross-check that the counted code is the same).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "chain_setup.hpp"

namespace bench {

template <Kind K, int N, typename... Tasks>
OpStats count_chain_ops(const ChainPoint<N>& point, std::size_t warmup, std::size_t steps,
                        std::vector<double>& torques) {
  auto counted = make_controller<K, Counted, N, Tasks...>(point);
  const auto refs = make_references<Counted, N, Tasks...>(point);
  std::vector<osftde::JointMeasurement<Counted, N>> table(kTableSize);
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
    for (int j = 0; j < N; ++j) torques.push_back(out.torque(j).value());
  }
  return stats;
}

}  // namespace bench
