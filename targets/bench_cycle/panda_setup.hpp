// What the Panda (7-DOF, osftde::models::panda) benchmark cases share: the
// model, the ready posture q_ready = (0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4), the
// task stacks (k = 1: ToolPositionTask; k = 2: + ToolOrientationTask; k = 3: +
// JointPostureTask<7> as a level; "2b": position + orientation + the null-space
// posture behaviour, the product's target configuration), the controllers'
// configuration for any scalar type and the input.
//
// Input: as on the planar chains (chain_setup.hpp), a table of kTableSize
// measurements sampled every 1 ms, q_j = q_ready_j + 0.1 rad sin(w t + 0.7 j),
// one period over the table, cycled through; references fixed at the task
// values of q_ready; open loop. OSFTDE's A_bar = s A(q_ready), s = 0.58 (a
// constant under-estimate of the inertia, computed once here).
#pragma once

#include <cmath>
#include <memory>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "chain_setup.hpp"  // Kind -> controller type, gains, gauss_metric, kTableSize, kPeriod
#include "osftde/models/panda.hpp"
#include "osftde/spatial_tasks.hpp"

namespace bench {

template <typename S>
using PandaModel = osftde::SpatialChain<S, 7>;
constexpr int kPandaDof = 7;
constexpr double kPandaNominalInertiaScale = 0.58;  // A_bar = s A(q_ready)

inline osftde::Vec<double, 7> panda_ready_posture() {
  osftde::Vec<double, 7> q;
  q << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
  return q;
}

// tau_max of the torque-limit metric: the Panda's limits (87 Nm joints 1-4,
// 12 Nm joints 5-7) scaled by 1e7. The metric diag(1/tau_max) only acts
// through its ratios, so this is the real metric, and the clamp never engages.
template <typename S>
osftde::Vec<S, 7> panda_gauss_torque_limit() {
  osftde::Vec<S, 7> t;
  t << S(87e7), S(87e7), S(87e7), S(87e7), S(12e7), S(12e7), S(12e7);
  return t;
}

struct PandaPoint {
  PandaModel<double> model = osftde::models::panda<double>();
  osftde::Vec<double, 7> q0 = panda_ready_posture();
  osftde::Mat<double, 7, 7> nominal_inertia_inverse;  // (s A(q_ready))^-1, OSFTDE's A_bar^-1
  osftde::SpatialTaskContext<double, 7> context0{};  // task values at q_ready (the references)
  std::vector<osftde::JointMeasurement<double, 7>> table;

  PandaPoint() {
    osftde::update_task_context(model, q0, osftde::Vec<double, 7>::Zero().eval(), false, context0);
    const osftde::Mat<double, 7, 7> a = kPandaNominalInertiaScale * osftde::mass_matrix(model, context0.kin);
    nominal_inertia_inverse = a.llt().solve(osftde::Mat<double, 7, 7>::Identity());
    const double w = 2 * kPi / (double(kTableSize) * kPeriod);
    table.resize(kTableSize);
    for (std::size_t s = 0; s < kTableSize; ++s) {
      const double t = double(s) * kPeriod;
      for (int j = 0; j < 7; ++j) {
        table[s].q(j) = q0(j) + 0.1 * std::sin(w * t + 0.7 * j);
        table[s].qd(j) = 0.1 * w * std::cos(w * t + 0.7 * j);
      }
    }
  }
};

template <Kind K, typename S, typename... Tasks>
using PandaControllerOf = typename ControllerFor<K, PandaModel<S>, Tasks...>::type;

// The controller of kind K on scalar S for the Panda; `behaviour` turns on the
// null-space posture behaviour (OSFTDE, OSF; the Gauss rows always have it).
template <Kind K, bool Behaviour, typename S, typename... Tasks>
std::unique_ptr<PandaControllerOf<K, S, Tasks...>> make_panda_controller(const PandaPoint& point) {
  using C = PandaControllerOf<K, S, Tasks...>;
  const PandaModel<S> model = osftde::models::panda<S>();
  typename C::Config config{};
  config.gains = std::make_tuple(benchmark_gains<S, Tasks::dim>()...);
  config.torque_limit.setConstant(S(1e9));  // open loop: keep the clamp from engaging
  if constexpr (K == Kind::osftde) {
    config.kinematics = model;
    config.nominal_inertia_inverse = point.nominal_inertia_inverse.template cast<S>();
    config.period = S(kPeriod);
    if constexpr (Behaviour) config.posture = benchmark_null_space_posture<S, 7>(point.q0);
  } else if constexpr (K == Kind::osf) {
    config.inertia_model = model;
    config.nonlinear_model = model;
    if constexpr (Behaviour) config.posture = benchmark_null_space_posture<S, 7>(point.q0);
  } else if constexpr (is_gauss(K)) {
    static_assert(Behaviour, "the Gauss rows have the posture u0 on");
    config.model = model;
    config.metric = gauss_metric(K);
    config.posture = benchmark_null_space_posture<S, 7>(point.q0);
    config.torque_limit = panda_gauss_torque_limit<S>();
  } else {
    static_assert(!Behaviour, "the pseudo-inverse controller has no posture behaviour");
    config.model = model;
  }
  auto controller = std::make_unique<C>(config);
  if constexpr (K == Kind::osftde) require_valid_nominal_inertia(*controller, "Panda");
  return controller;
}

template <typename S, typename... Tasks, std::size_t... I>
void set_panda_references(const PandaPoint& point, osftde::TaskReferences<S, Tasks...>& refs,
                          std::index_sequence<I...>) {
  ((std::get<I>(refs).position =
        std::tuple_element_t<I, std::tuple<Tasks...>>::value(point.context0).template cast<S>()),
   ...);
}
template <typename S, typename... Tasks>
osftde::TaskReferences<S, Tasks...> make_panda_references(const PandaPoint& point) {
  osftde::TaskReferences<S, Tasks...> refs;
  set_panda_references<S, Tasks...>(point, refs, std::index_sequence_for<Tasks...>{});
  return refs;
}

// FLOPs of one step() on the counting scalar (panda_count.cpp, -O0), as
// count_chain_ops.
template <Kind K, bool Behaviour, typename... Tasks>
OpStats count_panda_ops(const PandaPoint& point, std::size_t warmup, std::size_t steps, std::vector<double>& torques);

}  // namespace bench
