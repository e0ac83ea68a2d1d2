// The timed benchmark cases of one planar chain (see chain_setup.hpp for the
// chain, the tasks and the input): 3 controllers x k = 1..3 task stacks.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "chain_setup.hpp"
#include "timer.hpp"

namespace bench {

template <Kind K, int N, typename... Tasks>
class ChainCase final : public Case {
 public:
  explicit ChainCase(std::shared_ptr<const ChainPoint<N>> point)
      : point_(std::move(point)),
        controller_(make_controller<K, double, N, Tasks...>(*point_)),
        refs_(make_references<double, N, Tasks...>(*point_)) {
    info_.kind = K;
    info_.n = N;
    info_.k = int(sizeof...(Tasks));
    info_.task_dims = {Tasks::dim...};
    // k = 3 adds JointPostureTask<N>; the Gauss rows have the posture u0 on.
    info_.posture = is_gauss(K) ? Posture::null_space_behaviour : info_.k == 3 ? Posture::task : Posture::none;
  }

  const CaseInfo& info() const override { return info_; }

  void run_untimed(std::size_t steps) override {
    const auto* table = point_->table.data();
    double sum = 0;
    for (std::size_t s = 0; s < steps; ++s) {
      const auto out = controller_->step(table[index_], refs_);
      index_ = (index_ + 1) & (kTableSize - 1);
      sum += out.torque.sum();
    }
    g_sink = g_sink + sum;
  }

  void run_timed(std::int64_t* ns, std::size_t steps) override {
    const auto* table = point_->table.data();
    double sum = 0;
    double peak = 0;
    for (std::size_t s = 0; s < steps; ++s) {
      const auto& m = table[index_];
      index_ = (index_ + 1) & (kTableSize - 1);
      escape(m);
      const std::int64_t t0 = now_ns();
      const auto out = controller_->step(m, refs_);
      escape(out);
      const std::int64_t t1 = now_ns();
      ns[s] = t1 - t0;
      sum += out.torque.sum();
      peak = std::max(peak, out.torque.cwiseAbs().maxCoeff());
    }
    g_sink = g_sink + sum;
    max_abs_torque_ = std::max(max_abs_torque_, peak);
  }

  double max_abs_torque() const override { return max_abs_torque_; }

  OpStats count_ops(std::size_t warmup, std::size_t steps) override {
    std::vector<double> counted_torques;
    counted_torques.reserve(steps * N);
    OpStats stats = count_chain_ops<K, N, Tasks...>(*point_, warmup, steps, counted_torques);
    // Cross-check: a fresh double controller on the same inputs gives the same torques.
    auto twin = make_controller<K, double, N, Tasks...>(*point_);
    for (std::size_t s = 0; s < warmup + steps; ++s) {
      const auto out = twin->step(point_->table[s & (kTableSize - 1)], refs_);
      if (s < warmup) continue;
      for (int j = 0; j < N; ++j) {
        const double counted = counted_torques[(s - warmup) * N + std::size_t(j)];
        const double d = std::fabs(counted - out.torque(j)) / std::max(1.0, std::fabs(out.torque(j)));
        stats.max_torque_difference = std::max(stats.max_torque_difference, d);
      }
    }
    return stats;
  }

 private:
  std::shared_ptr<const ChainPoint<N>> point_;
  std::unique_ptr<ControllerOf<K, double, N, Tasks...>> controller_;
  osftde::TaskReferences<double, Tasks...> refs_;
  CaseInfo info_;
  std::size_t index_ = 0;
  double max_abs_torque_ = 0;
};

template <int N>
void add_chain_cases(CaseList& out) {
  using osftde::EndEffectorOrientationTask;
  using osftde::EndEffectorPositionTask;
  using osftde::JointPostureTask;
  auto point = std::make_shared<const ChainPoint<N>>();
  auto add_k = [&](auto kind_constant) {
    constexpr Kind K = decltype(kind_constant)::value;
    out.push_back(std::make_unique<ChainCase<K, N, EndEffectorPositionTask>>(point));
    out.push_back(std::make_unique<ChainCase<K, N, EndEffectorPositionTask, EndEffectorOrientationTask>>(point));
    out.push_back(std::make_unique<
                  ChainCase<K, N, EndEffectorPositionTask, EndEffectorOrientationTask, JointPostureTask<N>>>(point));
  };
  add_k(std::integral_constant<Kind, Kind::osftde>{});
  add_k(std::integral_constant<Kind, Kind::osf>{});
  add_k(std::integral_constant<Kind, Kind::pseudo_inverse>{});
}

}  // namespace bench
