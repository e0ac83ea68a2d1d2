// The rows of one robot on one scalar. CMake compiles this file per robot
// (-DBENCH_PLANAR_N=N: a planar chain; absent: the Panda) three times: the
// timed double rows with the release flags, -DBENCH_COUNTED=0, once per family
// (-DBENCH_PRIORITISED=1: the prioritised controllers; -DBENCH_GAUSS=1: the
// Gauss-principle ones), and the counting-scalar twins of both families in one
// unit, -DBENCH_COUNTED=1 -DBENCH_PRIORITISED=1 -DBENCH_GAUSS=1, at -O0 (a
// count does not depend on the optimisation level). Most of a unit's compile
// time is instantiating the robot's model, tasks and Eigen kernels, which both
// families share: one counting unit per robot costs about 70 % of two. The
// timed families stay apart: that lets the two cores share the work, and keeps
// GCC 12 -O3 from a -Wmaybe-uninitialized false positive on
// GaussController::step's metric switch that the inlining context of a
// combined unit triggers (planar n = 2).
//
// Rows, prioritised: osftde, osf, pseudo_inverse x k = 1, 2, 3 (k = 3: + joint
// posture as a level); on the Panda also osftde, osf at 2b (position +
// orientation + null-space posture behaviour, the target configuration).
// Gauss: the four metrics x {position; position + orientation stacked into one
// task}, posture u0 on (one controller type per task stack serves all four).
#include "cases.hpp"

#ifdef BENCH_PLANAR_N
#define BENCH_ROBOT PlanarChainRobot<BENCH_PLANAR_N>
#else
#define BENCH_ROBOT PandaRobot
#endif
#if BENCH_COUNTED
#define BENCH_SCALAR Counted
#else
#define BENCH_SCALAR double
#endif

namespace bench {

template <typename S, typename R, Kind K, bool Behaviour, typename... Tasks>
void add(CaseList& out, const std::shared_ptr<const Inputs<S, R>>& in) {
  out.push_back(std::make_unique<ControllerCase<S, K, Behaviour, R, Tasks...>>(in));
}

#if BENCH_PRIORITISED
template <typename S, typename R>
void add_cases(CaseList& out) {
  using P = typename R::Position;
  using O = typename R::Orientation;
  using J = osftde::JointPostureTask<R::dof>;
  const auto in = std::make_shared<const Inputs<S, R>>();
  auto stacks = [&](auto kind) {
    constexpr Kind K = decltype(kind)::value;
    add<S, R, K, false, P>(out, in);
    add<S, R, K, false, P, O>(out, in);
    add<S, R, K, false, P, O, J>(out, in);
  };
  stacks(std::integral_constant<Kind, Kind::osftde>{});
  stacks(std::integral_constant<Kind, Kind::osf>{});
  stacks(std::integral_constant<Kind, Kind::pseudo_inverse>{});
  if constexpr (R::id == Robot::panda) {
    add<S, R, Kind::osftde, true, P, O>(out, in);
    add<S, R, Kind::osf, true, P, O>(out, in);
  }
}
template void add_cases<BENCH_SCALAR, BENCH_ROBOT>(CaseList&);
#endif
#if BENCH_GAUSS
template <typename S, typename R>
void add_gauss_cases(CaseList& out) {
  using P = typename R::Position;
  using O = typename R::Orientation;
  const auto in = std::make_shared<const Inputs<S, R>>();
  auto stacks = [&](auto kind) {
    constexpr Kind K = decltype(kind)::value;
    add<S, R, K, true, P>(out, in);
    add<S, R, K, true, P, O>(out, in);
  };
  stacks(std::integral_constant<Kind, Kind::gauss_m2>{});
  stacks(std::integral_constant<Kind, Kind::gauss_m1>{});
  stacks(std::integral_constant<Kind, Kind::gauss_identity>{});
  stacks(std::integral_constant<Kind, Kind::gauss_torque_limit>{});
}
template void add_gauss_cases<BENCH_SCALAR, BENCH_ROBOT>(CaseList&);
#endif

}  // namespace bench
