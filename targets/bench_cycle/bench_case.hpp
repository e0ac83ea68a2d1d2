// One benchmark configuration (controller, n, k) behind a small virtual
// interface, so that main.cpp sees every (n, k) the same way while each
// chain_case.cpp translation unit instantiates the controllers of one n.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "counting_scalar.hpp"

namespace bench {

// osf_dart: the OSF law of osf.hpp written a second time on DART's dynamics
// (dart_panda_case.cpp, Panda only, built only when DART is found).
enum class Kind { osftde, osf, pseudo_inverse, gauss_m2, gauss_m1, gauss_identity, gauss_torque_limit, osf_dart };

inline const char* to_string(Kind k) {
  switch (k) {
    case Kind::osftde: return "osftde";
    case Kind::osf: return "osf";
    case Kind::pseudo_inverse: return "pseudo_inverse";
    case Kind::gauss_m2: return "gauss_m2";
    case Kind::gauss_m1: return "gauss_m1";
    case Kind::gauss_identity: return "gauss_identity";
    case Kind::gauss_torque_limit: return "gauss_torque_limit";
    case Kind::osf_dart: return "osf_dart";
  }
  return "?";
}

constexpr bool is_gauss(Kind k) {
  return k == Kind::gauss_m2 || k == Kind::gauss_m1 || k == Kind::gauss_identity || k == Kind::gauss_torque_limit;
}

// Which robot a row is on, and how its joint posture is held.
enum class Robot { planar, panda };
enum class Posture {
  none,                  // tasks only
  task,                  // JointPostureTask<N> as the lowest priority level
  null_space_behaviour,  // NullSpacePosture enabled: projected joint PD, no task inertia
};
inline const char* to_string(Robot r) { return r == Robot::planar ? "planar" : "panda"; }
inline const char* to_string(Posture p) {
  switch (p) {
    case Posture::none: return "none";
    case Posture::task: return "task";
    case Posture::null_space_behaviour: return "null_space_behaviour";
  }
  return "?";
}

struct CaseInfo {
  Kind kind = Kind::osftde;
  int n = 0;                   // degrees of freedom
  int k = 0;                   // number of tasks
  std::vector<int> task_dims;  // m_1 .. m_k, in priority order
  Robot robot = Robot::planar;
  Posture posture = Posture::none;
  // controller:n:k on the planar chains, controller:panda:k on the Panda; k
  // gets a 'b' suffix when the null-space posture behaviour is on (e.g.
  // osftde:panda:2b, gauss_m1:7:1b). --only matches these (harness.cpp).
  std::string label() const {
    return std::string(to_string(kind)) + ":" + (robot == Robot::panda ? std::string("panda") : std::to_string(n)) +
           ":" + std::to_string(k) + (posture == Posture::null_space_behaviour ? "b" : "");
  }
};

// Operation counts of one step(), over a run of steps of the counting-scalar twin.
struct OpStats {
  std::size_t steps = 0;
  OpCounts total;                 // summed over the steps
  std::uint64_t flops_min = 0;    // per step
  std::uint64_t flops_max = 0;    // per step (differs from min when a data-dependent
                                  // path, e.g. an eigen-decomposition, iterates)
  std::size_t singular_steps = 0; // steps whose status was singular_task
  double max_torque_difference = 0;  // max |tau_counted - tau_double| / max(1, |tau_double|) (sanity)
  // false when the row has no counting twin (osf_dart: DART's operations
  // cannot be counted); flops are then unknown, not zero.
  bool flops_counted = true;
  // osf_dart: max |tau_dart - tau_osf| / max(1, |tau_osf|) against OsfController
  // on the same inputs; NaN on the other rows.
  double torque_difference_vs_osf = std::numeric_limits<double>::quiet_NaN();
  double flops_mean() const { return steps ? double(total.flops()) / double(steps) : 0.0; }
  double per_step(std::uint64_t c) const { return steps ? double(c) / double(steps) : 0.0; }
};

class Case {
 public:
  virtual ~Case() = default;
  virtual const CaseInfo& info() const = 0;
  // steps on the measurement table, no timing (warm-up, callgrind).
  virtual void run_untimed(std::size_t steps) = 0;
  // steps, each timed on its own; ns[i] = duration of step i. No allocation.
  virtual void run_timed(std::int64_t* ns, std::size_t steps) = 0;
  // A fresh controller on the counting scalar (and a fresh double twin, as a
  // cross-check) over `steps` table entries after `warmup` steps.
  virtual OpStats count_ops(std::size_t warmup, std::size_t steps) = 0;
  // Largest |torque| commanded in run_timed so far (the input is open loop:
  // OSFTDE's delayed force integrates the mismatch, so this shows whether the
  // clamp at 1e9 ever engaged).
  virtual double max_abs_torque() const = 0;
};

using CaseList = std::vector<std::unique_ptr<Case>>;

// Appends the 9 cases (3 controllers x k = 1..3) of the N-link chain.
// Defined in chain_case.hpp, instantiated once per N in chain_n<N>.cpp.
template <int N>
void add_chain_cases(CaseList& out);

// Appends the 8 Gauss-principle cases of the N-link chain (4 metrics x k = 1, 2,
// null-space posture on). gauss_chain_case.hpp, gauss_chain_n.cpp.
template <int N>
void add_gauss_chain_cases(CaseList& out);

// Appends the Panda (7-DOF) cases. panda_case.cpp.
void add_panda_cases(CaseList& out);

// Appends the osf_dart Panda cases after checking DART's model of the Panda
// against osftde::models::panda (none if the check fails) and returns a line
// for the report (DART version, check result). dart_panda_case.cpp, compiled
// only when DART was found (OSFTDE_BENCH_HAVE_DART).
std::string add_dart_panda_cases(CaseList& out);

// Sink the benchmark writes every torque into, so no step can be optimised away.
extern volatile double g_sink;

}  // namespace bench
