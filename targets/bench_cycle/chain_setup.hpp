// What the benchmark cases of one planar chain share: N equal uniform rods
// (uniform_rod_chain<double, N>(1.5 / N, 1.0): total length 1.5 m, 1 kg per
// link, centre of mass mid-link, inertia m l^2 / 12), the three task stacks
// (k = 1: EE position; k = 2: + EE orientation; k = 3: + joint posture), the
// controllers' configuration for any scalar type, and the input.
//
// Input: a table of kTableSize joint measurements sampled every 1 ms from a
// smooth periodic trajectory around the benchmark posture, cycled through;
// references fixed at the posture's task values. The measurements are not the
// response of a plant to the torques (open loop), which is all a cost
// benchmark needs.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "bench_case.hpp"
#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"

namespace bench {

constexpr std::size_t kTableSize = 1024;  // power of two: the index wraps with a mask
constexpr double kPeriod = 1e-3;          // control period L [s]
constexpr double kPi = 3.14159265358979323846;

// Benchmark posture: first joint 30 deg, every further joint 120/N deg (a
// gentle curl, far from the stretched singularity for every N).
template <int N>
osftde::Vec<double, N> benchmark_posture() {
  osftde::Vec<double, N> q;
  q(0) = kPi / 6;
  for (int i = 1; i < N; ++i) q(i) = (120.0 / N) * kPi / 180;
  return q;
}

// Everything shared by the 9 cases of one chain, in double.
template <int N>
struct ChainPoint {
  osftde::PlanarChain<double, N> model = osftde::uniform_rod_chain<double, N>(1.5 / N, 1.0);
  osftde::Vec<double, N> q0 = benchmark_posture<N>();
  osftde::Mat<double, N, N> nominal_inertia_inverse;  // A(q0)^-1, OSFTDE's A_bar^-1
  osftde::PlanarTaskContext<double, N> context0{};   // task values at q0 (the references)
  std::vector<osftde::JointMeasurement<double, N>> table;

  ChainPoint() {
    osftde::update_task_context(model, q0, osftde::Vec<double, N>::Zero().eval(), false, context0);
    const osftde::Mat<double, N, N> a = osftde::mass_matrix(model, context0.kin);
    nominal_inertia_inverse = a.llt().solve(osftde::Mat<double, N, N>::Identity());
    // q_j(t) = q0_j + 0.1 rad sin(w t + 0.7 j), one period over the table.
    const double w = 2 * kPi / (double(kTableSize) * kPeriod);
    table.resize(kTableSize);
    for (std::size_t s = 0; s < kTableSize; ++s) {
      const double t = double(s) * kPeriod;
      for (int j = 0; j < N; ++j) {
        table[s].q(j) = q0(j) + 0.1 * std::sin(w * t + 0.7 * j);
        table[s].qd(j) = 0.1 * w * std::cos(w * t + 0.7 * j);
      }
    }
  }
};

template <Kind K, typename Model, typename... Tasks>
struct ControllerFor;
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::osftde, Model, Tasks...> {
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

// The four Gauss-principle metrics are one controller type (the metric is a
// run-time Config field), so they share one instantiation.
template <Kind K, typename Model, typename... Tasks>
struct GaussControllerFor {
  using type = osftde::GaussController<Model, Tasks...>;
};
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::gauss_m2, Model, Tasks...> : GaussControllerFor<Kind::gauss_m2, Model, Tasks...> {};
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::gauss_m1, Model, Tasks...> : GaussControllerFor<Kind::gauss_m1, Model, Tasks...> {};
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::gauss_identity, Model, Tasks...> : GaussControllerFor<Kind::gauss_identity, Model, Tasks...> {};
template <typename Model, typename... Tasks>
struct ControllerFor<Kind::gauss_torque_limit, Model, Tasks...>
    : GaussControllerFor<Kind::gauss_torque_limit, Model, Tasks...> {};

constexpr osftde::GaussMetric gauss_metric(Kind k) {
  switch (k) {
    case Kind::gauss_m2: return osftde::GaussMetric::inverse_inertia_squared;
    case Kind::gauss_identity: return osftde::GaussMetric::identity;
    case Kind::gauss_torque_limit: return osftde::GaussMetric::inverse_torque_limit;
    default: return osftde::GaussMetric::inverse_inertia;
  }
}

// The null-space posture behaviour of the benchmark: PD towards `rest` with
// K_P0 = 25 /s^2, K_D0 = 10 /s.
template <typename S, int N>
osftde::NullSpacePosture<S, N> benchmark_null_space_posture(const osftde::Vec<double, N>& rest) {
  osftde::NullSpacePosture<S, N> p;
  p.enabled = true;
  p.rest = rest.template cast<S>();
  p.kp.setConstant(S(25.0));
  p.kv.setConstant(S(10.0));
  return p;
}

template <Kind K, typename S, int N, typename... Tasks>
using ControllerOf = typename ControllerFor<K, osftde::PlanarChain<S, N>, Tasks...>::type;

template <typename S, int M>
osftde::PositionGains<S, M> benchmark_gains() {
  osftde::PositionGains<S, M> g;
  g.kp.setConstant(S(100.0));  // /s^2, as in the paper scenario
  g.kv.setConstant(S(20.0));   // /s
  return g;
}

// An OSFTDE that refused the benchmark's A_bar^-1 would time its fault path
// (zero torque) and report tiny costs: stop the benchmark instead.
template <typename C>
void require_valid_nominal_inertia(const C& controller, const char* robot) {
  if (!controller.nominal_inertia_valid()) {
    std::fprintf(stderr, "bench_cycle: OSFTDE refused the %s benchmark's A_bar^-1 (not symmetric positive definite)\n",
                 robot);
    std::exit(2);
  }
}

// The controller of kind K on scalar S for the chain of `point`.
template <Kind K, typename S, int N, typename... Tasks>
std::unique_ptr<ControllerOf<K, S, N, Tasks...>> make_controller(const ChainPoint<N>& point) {
  using C = ControllerOf<K, S, N, Tasks...>;
  const osftde::PlanarChain<S, N> model = osftde::uniform_rod_chain<S, N>(S(1.5 / N), S(1.0));
  typename C::Config config{};
  config.gains = std::make_tuple(benchmark_gains<S, Tasks::dim>()...);
  config.torque_limit.setConstant(S(1e9));  // open loop: keep the clamp from engaging
  if constexpr (K == Kind::osftde) {
    config.kinematics = model;
    config.nominal_inertia_inverse = point.nominal_inertia_inverse.template cast<S>();
    config.period = S(kPeriod);
  } else if constexpr (K == Kind::osf) {
    config.inertia_model = model;
    config.nonlinear_model = model;
  } else if constexpr (is_gauss(K)) {
    // Gauss rows: the posture u0 on, towards the benchmark posture. tau_max of
    // the torque-limit metric: graded 1e9 / (j + 1), so that the metric is not
    // a multiple of the identity and the clamp still never engages.
    config.model = model;
    config.metric = gauss_metric(K);
    config.posture = benchmark_null_space_posture<S, N>(point.q0);
    for (int j = 0; j < N; ++j) config.torque_limit(j) = S(1e9 / (j + 1));
  } else {
    config.model = model;
  }
  auto controller = std::make_unique<C>(config);
  if constexpr (K == Kind::osftde) require_valid_nominal_inertia(*controller, "planar chain");
  return controller;
}

// References: every task's value at the benchmark posture, zero velocity and acceleration.
template <typename S, int N, typename... Tasks, std::size_t... I>
void set_references(const ChainPoint<N>& point, osftde::TaskReferences<S, Tasks...>& refs,
                    std::index_sequence<I...>) {
  ((std::get<I>(refs).position =
        std::tuple_element_t<I, std::tuple<Tasks...>>::value(point.context0).template cast<S>()),
   ...);
}
template <typename S, int N, typename... Tasks>
osftde::TaskReferences<S, Tasks...> make_references(const ChainPoint<N>& point) {
  osftde::TaskReferences<S, Tasks...> refs;
  set_references<S, N, Tasks...>(point, refs, std::index_sequence_for<Tasks...>{});
  return refs;
}

// FLOPs and other operations of one step(), on the counting scalar, over
// `steps` table entries after `warmup`; appends the N torques of each counted
// step to `torques`. Defined in chain_count.hpp, instantiated in
// chain_count_n.cpp (compiled without optimisation: an operation count does
// not depend on it, and it keeps the build short).
template <Kind K, int N, typename... Tasks>
OpStats count_chain_ops(const ChainPoint<N>& point, std::size_t warmup, std::size_t steps,
                        std::vector<double>& torques);

}  // namespace bench
