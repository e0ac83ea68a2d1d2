// The rows of some robots on one scalar. CMake compiles this file several
// times, each unit for the robots it names (-DBENCH_ROBOT_2 ... -DBENCH_ROBOT_12:
// planar chains; -DBENCH_ROBOT_PANDA: the Panda): the timed double rows with
// the release flags, -DBENCH_COUNTED=0, one robot and one family per unit
// (-DBENCH_PRIORITISED=1: the prioritised controllers; -DBENCH_GAUSS=1: the
// Gauss-principle ones), and the counting-scalar twins of both families,
// -DBENCH_COUNTED=1 -DBENCH_PRIORITISED=1 -DBENCH_GAUSS=1, at -O0 (a count does
// not depend on the optimisation level), the two smallest robots in one unit.
// Most of a unit's compile time is instantiating models, tasks and Eigen
// kernels, and what two units of the same scalar share (the eigensolvers and
// Cholesky factors of the small task sizes, Eigen's product kernels, the case
// machinery) is compiled once per unit: one counting unit per robot and both
// families costs about 70 % of two, and the counting twins of n = 2 and 3
// share a unit for the same reason. The timed rows stay one robot and one
// family per unit: their code must not depend on what else a unit holds (GCC's
// inlining limits are per unit; merging the families also triggered a GCC 12
// -O3 -Wmaybe-uninitialized false positive on GaussController::step's metric
// switch, planar n = 2), and that lets the two cores share the work.
//
// Rows, prioritised: osftde, osf, pseudo_inverse x k = 1, 2, 3 (k = 3: + joint
// posture as a level); on the Panda also osftde, osf at 2b (position +
// orientation + null-space posture behaviour, the target configuration), and
// osftde_scheduled at 2b (the same with the scheduled A_bar).
// Gauss: the four metrics x {position; position + orientation stacked into one
// task}, posture u0 on (one controller type per task stack serves all four).
#include "cases.hpp"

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
    add<S, R, Kind::osftde_scheduled, true, P, O>(out, in);
    add<S, R, Kind::osf, true, P, O>(out, in);
  }
}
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
#endif

// The rows of this unit's robots (explicit instantiations: main.cpp calls them).
#if BENCH_PRIORITISED && BENCH_GAUSS
#define BENCH_ROWS(...) \
  template void add_cases<BENCH_SCALAR, __VA_ARGS__>(CaseList&); \
  template void add_gauss_cases<BENCH_SCALAR, __VA_ARGS__>(CaseList&);
#elif BENCH_PRIORITISED
#define BENCH_ROWS(...) template void add_cases<BENCH_SCALAR, __VA_ARGS__>(CaseList&);
#else
#define BENCH_ROWS(...) template void add_gauss_cases<BENCH_SCALAR, __VA_ARGS__>(CaseList&);
#endif
#ifdef BENCH_ROBOT_2
BENCH_ROWS(PlanarChainRobot<2>)
#endif
#ifdef BENCH_ROBOT_3
BENCH_ROWS(PlanarChainRobot<3>)
#endif
#ifdef BENCH_ROBOT_5
BENCH_ROWS(PlanarChainRobot<5>)
#endif
#ifdef BENCH_ROBOT_7
BENCH_ROWS(PlanarChainRobot<7>)
#endif
#ifdef BENCH_ROBOT_12
BENCH_ROWS(PlanarChainRobot<12>)
#endif
#ifdef BENCH_ROBOT_PANDA
BENCH_ROWS(PandaRobot)
#endif

}  // namespace bench
