// The benchmark rows: one case template over robot, scalar, controller kind
// and task stack.
//
// Robots: planar chains of N equal uniform rods (uniform_rod_chain<S, N>(1.5 / N,
// 1.0): 1.5 m total, 1 kg per link, centre of mass mid-link, inertia m l^2 / 12),
// and the 7-DOF Panda (osftde::models::panda). Tasks: k = 1 end-effector
// position; k = 2 + orientation; k = 3 + JointPostureTask<N> as a level; label
// suffix 'b': the null-space posture behaviour (the Panda's "2b" = position +
// orientation + posture, the product's target; the Gauss rows always have it).
//
// Input: a table of kTableSize joint measurements sampled every 1 ms from a
// smooth periodic trajectory around the robot's benchmark posture q0,
// q_j = q0_j + 0.1 rad sin(w t + 0.7 j), one period over the table, cycled
// through; references fixed at q0's task values. Open loop: the measurements
// are not the response of a plant to the torques, which is all a cost
// benchmark needs. OSFTDE's A_bar = s A(q0) (s = 1 on the chains, its inverse
// computed once here; on the Panda the generated header's, s = 0.5786, a
// constant under-estimate: cmake/panda_nominal_inertia.cmake; the
// osftde_scheduled row: the generated 9-cell schedule, the input's postures all
// in its middle cell, so the row times the cell check, not a switch). The
// input, gains, posture behaviour and A_bar are sim/step_replay.hpp's, which
// the Cortex-M7 image's Panda run replays too.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>


#include "bench.hpp"
#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/sim/step_replay.hpp"
#include "osftde_generated/nominal_inertia_panda_schedule.hpp"
#include "osftde/spatial_tasks.hpp"
#include "timer.hpp"

namespace bench {

constexpr std::size_t kTableSize = osftde::sim::kReplaySamples;  // power of two: the index wraps with a mask
constexpr double kPeriod = osftde::sim::kReplayPeriod;            // control period L [s]
using osftde::kPi;

template <int N>
struct PlanarChainRobot {
  static constexpr Robot id = Robot::planar;
  static constexpr int dof = N;
  static constexpr const char* name = "planar chain";
  // OSFTDE's A_bar^-1 = A(q0)^-1.
  static osftde::Mat<double, N, N> nominal_inertia_inverse(const osftde::PlanarChain<double, N>& model,
                                                           const osftde::Vec<double, N>& q0) {
    return osftde::sim::replay_nominal_inertia_inverse(model, q0, 1.0);
  }
  template <typename S>
  using Model = osftde::PlanarChain<S, N>;
  using Position = osftde::EndEffectorPositionTask;
  using Orientation = osftde::EndEffectorOrientationTask;
  template <typename S>
  static Model<S> model() { return osftde::uniform_rod_chain<S, N>(S(1.5 / N), S(1.0)); }
  // First joint 30 deg, every further joint 120/N deg (a gentle curl, far from
  // the stretched singularity for every N).
  static osftde::Vec<double, N> posture() {
    osftde::Vec<double, N> q;
    q(0) = kPi / 6;
    for (int i = 1; i < N; ++i) q(i) = (120.0 / N) * kPi / 180;
    return q;
  }
  // tau_max of the Gauss torque-limit metric: graded 1e9 / (j + 1), so that
  // the metric is not a multiple of the identity and the clamp never engages.
  template <typename S>
  static osftde::Vec<S, N> gauss_torque_limit() {
    osftde::Vec<S, N> t;
    for (int j = 0; j < N; ++j) t(j) = S(1e9 / (j + 1));
    return t;
  }
};

struct PandaRobot {
  static constexpr Robot id = Robot::panda;
  static constexpr int dof = 7;
  static constexpr const char* name = "Panda";
  // OSFTDE's A_bar^-1: the generated header's (sim/step_replay.hpp).
  static osftde::Mat<double, 7, 7> nominal_inertia_inverse(const osftde::SpatialChain<double, 7>&,
                                                           const osftde::Vec<double, 7>&) {
    return osftde::sim::panda_nominal_inertia_inverse();
  }
  template <typename S>
  using Model = osftde::SpatialChain<S, 7>;
  using Position = osftde::ToolPositionTask;
  using Orientation = osftde::ToolOrientationTask;
  template <typename S>
  static Model<S> model() { return osftde::models::panda<S>(); }
  static osftde::Vec<double, 7> posture() { return osftde::sim::panda_ready_posture(); }
  // The Panda's limits (87 Nm joints 1-4, 12 Nm joints 5-7) scaled by 1e7: the
  // metric diag(1/tau_max) acts through its ratios only, the clamp never engages.
  template <typename S>
  static osftde::Vec<S, 7> gauss_torque_limit() {
    osftde::Vec<S, 7> t;
    t << S(87e7), S(87e7), S(87e7), S(87e7), S(12e7), S(12e7), S(12e7);
    return t;
  }
};

// Everything the rows of one robot R (PlanarChainRobot<N>, PandaRobot) share, in double.
template <typename R>
struct Point {
  static constexpr int N = R::dof;
  using Model = typename R::template Model<double>;
  Model model = R::template model<double>();
  osftde::Vec<double, N> q0 = R::posture();
  osftde::Mat<double, N, N> nominal_inertia_inverse;                // (s A(q0))^-1, OSFTDE's A_bar^-1
  typename osftde::model_traits<Model>::Context context0{};  // task values at q0 (the references)
  std::vector<osftde::JointMeasurement<double, N>> table;

  Point() {
    osftde::update_task_context(model, q0, osftde::Vec<double, N>::Zero().eval(), false, context0);
    nominal_inertia_inverse = R::nominal_inertia_inverse(model, q0);
    table.resize(kTableSize);
    for (std::size_t s = 0; s < kTableSize; ++s) table[s] = osftde::sim::replay_sample<N>(q0, s);
  }
};

// The point and its table on scalar S, shared by all rows of one (robot, S).
template <typename S, typename R>
struct Inputs {
  Point<R> point;
  std::vector<osftde::JointMeasurement<S, R::dof>> table;
  Inputs() : table(kTableSize) {
    for (std::size_t s = 0; s < kTableSize; ++s) {
      table[s].q = point.table[s].q.template cast<S>();
      table[s].qd = point.table[s].qd.template cast<S>();
    }
  }
};

template <Kind K, typename Model, typename... Tasks>
struct ControllerFor {  // the four Gauss metrics are one type (the metric is a Config field)
  static_assert(is_gauss(K), "");
  using type = osftde::GaussController<Model, Tasks...>;
};
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::osftde, Model, Tasks...> {
  using type = osftde::OsftdeController<Model, Tasks...>;
};
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::osftde_scheduled, Model, Tasks...> {
  using type = osftde::OsftdeController<Model, Tasks...>;
};
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::osf, Model, Tasks...> {
  using type = osftde::OsfController<Model, Tasks...>;
};
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::pseudo_inverse, Model, Tasks...> {
  using type = osftde::PseudoInverseController<Model, Tasks...>;
};
template <Kind K, typename S, typename R, typename... Tasks>
using ControllerOf = typename ControllerFor<K, typename R::template Model<S>, Tasks...>::type;

constexpr osftde::GaussMetric gauss_metric(Kind k) {
  return k == Kind::gauss_m2         ? osftde::GaussMetric::inverse_inertia_squared
         : k == Kind::gauss_identity ? osftde::GaussMetric::identity
         : k == Kind::gauss_torque_limit ? osftde::GaussMetric::inverse_torque_limit
                                         : osftde::GaussMetric::inverse_inertia;
}

// Task gains K_p = 100 /s^2, K_v = 20 /s, as in the paper scenario.
template <typename S, int M>
osftde::PositionGains<S, M> benchmark_gains() {
  return osftde::sim::replay_task_gains<S, M>();
}

// The null-space posture behaviour: PD towards q0, K_P0 = 25 /s^2, K_D0 = 10 /s.
template <typename S, int N>
osftde::NullSpacePosture<S, N> benchmark_null_space_posture(const osftde::Vec<double, N>& rest) {
  return osftde::sim::replay_null_space_posture<S, N>(rest);
}

// The controller of kind K on scalar S; Behaviour turns on the null-space
// posture behaviour (OSFTDE, OSF; the Gauss rows always have it).
template <Kind K, bool Behaviour, typename S, typename R, typename... Tasks>
std::unique_ptr<ControllerOf<K, S, R, Tasks...>> make_controller(const Point<R>& point) {
  using C = ControllerOf<K, S, R, Tasks...>;
  const auto model = R::template model<S>();
  typename C::Config config{};
  config.gains = std::make_tuple(benchmark_gains<S, Tasks::dim>()...);
  config.torque_limit.setConstant(S(1e9));  // open loop: keep the clamp from engaging
  if constexpr (is_osftde(K)) {
    config.kinematics = model;
    config.nominal_inertia_inverse = point.nominal_inertia_inverse.template cast<S>();
    config.period = S(kPeriod);
    if constexpr (K == Kind::osftde_scheduled) config.schedule = &osftde::generated::panda_schedule;
  } else if constexpr (K == Kind::osf) {
    config.inertia_model = model;
    config.nonlinear_model = model;
  } else {
    static_assert(is_gauss(K) || !Behaviour, "the pseudo-inverse controller has no posture behaviour");
    config.model = model;
  }
  if constexpr (is_gauss(K)) {
    static_assert(Behaviour, "the Gauss rows have the posture u0 on");
    config.metric = gauss_metric(K);
    config.torque_limit = R::template gauss_torque_limit<S>();
  }
  if constexpr (Behaviour) config.posture = benchmark_null_space_posture<S, R::dof>(point.q0);
  auto controller = std::make_unique<C>(config);
  if constexpr (is_osftde(K)) {
    // An OSFTDE that refused A_bar^-1 (or its schedule) would time its fault path (zero torque).
    if (!controller->nominal_inertia_valid()) {
      std::fprintf(stderr, "bench_cycle: OSFTDE refused the %s benchmark's A_bar^-1 (not symmetric positive definite)\n",
                   R::name);
      std::exit(2);
    }
  }
  return controller;
}

// References: every task's value at q0, zero velocity and acceleration.
template <typename S, typename R, typename... Tasks>
osftde::TaskReferences<S, Tasks...> make_references(const Point<R>& point) {
  osftde::TaskReferences<S, Tasks...> refs;
  std::apply([&](auto&... r) { ((r.position = Tasks::value(point.context0).template cast<S>()), ...); }, refs);
  return refs;
}

inline double to_double(double x) { return x; }
inline double to_double(const Counted& x) { return x.value(); }

template <typename S, Kind K, bool Behaviour, typename R, typename... Tasks>
class ControllerCase final : public Case {
  static constexpr int N = R::dof;

 public:
  explicit ControllerCase(std::shared_ptr<const Inputs<S, R>> inputs)
      : in_(std::move(inputs)),
        controller_(make_controller<K, Behaviour, S, R, Tasks...>(in_->point)),
        refs_(make_references<S, R, Tasks...>(in_->point)) {
    info_.kind = K;
    info_.robot = R::id;
    info_.n = N;
    info_.k = int(sizeof...(Tasks));
    info_.task_dims = {Tasks::dim...};
    info_.posture = Behaviour ? Posture::null_space_behaviour : info_.k == 3 ? Posture::task : Posture::none;
  }

  const CaseInfo& info() const override { return info_; }
  double max_abs_torque() const override { return max_abs_torque_; }

  void run_untimed(std::size_t steps) override {
    const auto* table = in_->table.data();
    double sum = 0;
    for (std::size_t s = 0; s < steps; ++s) {
      const auto out = controller_->step(table[index_], refs_);
      index_ = (index_ + 1) & (kTableSize - 1);
      sum += to_double(out.torque.sum());
    }
    g_sink = g_sink + sum;
  }

  void run_timed(std::int64_t* ns, std::size_t steps) override {
    const auto* table = in_->table.data();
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
      sum += to_double(out.torque.sum());
      peak = std::max(peak, to_double(out.torque.cwiseAbs().maxCoeff()));
    }
    g_sink = g_sink + sum;
    max_abs_torque_ = std::max(max_abs_torque_, peak);
  }

  Replay replay(std::size_t warmup, std::size_t steps) const override {
    auto fresh = make_controller<K, Behaviour, S, R, Tasks...>(in_->point);
    Replay r;
    r.counted = std::is_same_v<S, Counted>;
    r.flops_min = ~std::uint64_t(0);
    r.torques.reserve(steps * N);
    for (std::size_t s = 0; s < warmup + steps; ++s) {
      osftde::StepOutput<S, N> out;
      const OpCounts used = osftde::sim::counted_ops([&] { out = fresh->step(in_->table[s & (kTableSize - 1)], refs_); });
      if (s < warmup) continue;  // the first step has no time-delay history
      ++r.steps;
      r.total += used;
      r.flops_min = std::min(r.flops_min, used.flops());
      r.flops_max = std::max(r.flops_max, used.flops());
      if (out.status == osftde::StepStatus::singular_task) ++r.singular_steps;
      for (int j = 0; j < N; ++j) r.torques.push_back(to_double(out.torque(j)));
    }
    return r;
  }

 private:
  std::shared_ptr<const Inputs<S, R>> in_;
  std::unique_ptr<ControllerOf<K, S, R, Tasks...>> controller_;
  osftde::TaskReferences<S, Tasks...> refs_;
  CaseInfo info_;
  std::size_t index_ = 0;
  double max_abs_torque_ = 0;
};

}  // namespace bench
