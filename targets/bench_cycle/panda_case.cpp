// The timed Panda cases (see panda_setup.hpp): osftde, osf, pseudo_inverse x
// k = 1..3; osftde, osf with position + orientation + the null-space posture
// behaviour (the target configuration, label "2b"); the four Gauss metrics x
// {position, position + orientation}, posture u0 on.
#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "panda_setup.hpp"
#include "timer.hpp"

namespace bench {

namespace {

template <Kind K, bool Behaviour, typename... Tasks>
class PandaCase final : public Case {
 public:
  explicit PandaCase(std::shared_ptr<const PandaPoint> point)
      : point_(std::move(point)),
        controller_(make_panda_controller<K, Behaviour, double, Tasks...>(*point_)),
        refs_(make_panda_references<double, Tasks...>(*point_)) {
    info_.kind = K;
    info_.n = kPandaDof;
    info_.k = int(sizeof...(Tasks));
    info_.task_dims = {Tasks::dim...};
    info_.robot = Robot::panda;
    info_.posture = Behaviour ? Posture::null_space_behaviour : info_.k == 3 ? Posture::task : Posture::none;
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
    counted_torques.reserve(steps * kPandaDof);
    OpStats stats = count_panda_ops<K, Behaviour, Tasks...>(*point_, warmup, steps, counted_torques);
    // Cross-check: a fresh double controller on the same inputs gives the same torques.
    auto twin = make_panda_controller<K, Behaviour, double, Tasks...>(*point_);
    for (std::size_t s = 0; s < warmup + steps; ++s) {
      const auto out = twin->step(point_->table[s & (kTableSize - 1)], refs_);
      if (s < warmup) continue;
      for (int j = 0; j < kPandaDof; ++j) {
        const double counted = counted_torques[(s - warmup) * kPandaDof + std::size_t(j)];
        const double d = std::fabs(counted - out.torque(j)) / std::max(1.0, std::fabs(out.torque(j)));
        stats.max_torque_difference = std::max(stats.max_torque_difference, d);
      }
    }
    return stats;
  }

 private:
  std::shared_ptr<const PandaPoint> point_;
  std::unique_ptr<PandaControllerOf<K, double, Tasks...>> controller_;
  osftde::TaskReferences<double, Tasks...> refs_;
  CaseInfo info_;
  std::size_t index_ = 0;
  double max_abs_torque_ = 0;
};

}  // namespace

void add_panda_cases(CaseList& out) {
  using osftde::JointPostureTask;
  using osftde::ToolOrientationTask;
  using osftde::ToolPositionTask;
  auto point = std::make_shared<const PandaPoint>();
  auto add_k = [&](auto kind_constant) {
    constexpr Kind K = decltype(kind_constant)::value;
    out.push_back(std::make_unique<PandaCase<K, false, ToolPositionTask>>(point));
    out.push_back(std::make_unique<PandaCase<K, false, ToolPositionTask, ToolOrientationTask>>(point));
    out.push_back(
        std::make_unique<PandaCase<K, false, ToolPositionTask, ToolOrientationTask, JointPostureTask<7>>>(point));
  };
  add_k(std::integral_constant<Kind, Kind::osftde>{});
  add_k(std::integral_constant<Kind, Kind::osf>{});
  add_k(std::integral_constant<Kind, Kind::pseudo_inverse>{});
  // The target configuration: position + orientation + null-space posture behaviour.
  out.push_back(std::make_unique<PandaCase<Kind::osftde, true, ToolPositionTask, ToolOrientationTask>>(point));
  out.push_back(std::make_unique<PandaCase<Kind::osf, true, ToolPositionTask, ToolOrientationTask>>(point));
  auto add_gauss = [&](auto kind_constant) {
    constexpr Kind K = decltype(kind_constant)::value;
    out.push_back(std::make_unique<PandaCase<K, true, ToolPositionTask>>(point));
    out.push_back(std::make_unique<PandaCase<K, true, ToolPositionTask, ToolOrientationTask>>(point));
  };
  add_gauss(std::integral_constant<Kind, Kind::gauss_m2>{});
  add_gauss(std::integral_constant<Kind, Kind::gauss_m1>{});
  add_gauss(std::integral_constant<Kind, Kind::gauss_identity>{});
  add_gauss(std::integral_constant<Kind, Kind::gauss_torque_limit>{});
}

}  // namespace bench
