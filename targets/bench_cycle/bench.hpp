// What the harness sees of a benchmark row: which configuration it is
// (CaseInfo) and a small virtual interface to run, time and replay it. The
// rows themselves are one template over robot, scalar, controller and task
// stack (cases.hpp), registered per robot (robot_cases.cpp), plus the peers
// on general-purpose dynamics libraries (peer_osf.hpp: osf_dart, osf_kdl).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "osftde/sim/counting_scalar.hpp"

namespace bench {

using osftde::sim::Counted;
using osftde::sim::OpCounts;

// osf_dart / osf_kdl: the OSF law of osf.hpp written a second time on DART and
// on Orocos KDL (Panda only, built only when the library is found).
// osftde_scheduled: OSFTDE with the configuration-scheduled A_bar (Panda only,
// the generated 9-cell table over joints 2 and 4; the input stays in one cell).
enum class Kind {
  osftde, osf, pseudo_inverse, gauss_m2, gauss_m1, gauss_identity, gauss_torque_limit, osf_dart, osf_kdl, osftde_scheduled
};
constexpr Kind kAllKinds[] = {Kind::osftde,   Kind::osf,            Kind::pseudo_inverse,
                              Kind::gauss_m2, Kind::gauss_m1,       Kind::gauss_identity,
                              Kind::gauss_torque_limit, Kind::osf_dart, Kind::osf_kdl, Kind::osftde_scheduled};
constexpr const char* to_string(Kind k) {
  constexpr const char* names[] = {"osftde",         "osf",      "pseudo_inverse", "gauss_m2", "gauss_m1",
                                   "gauss_identity", "gauss_torque_limit", "osf_dart", "osf_kdl", "osftde_scheduled"};
  return names[int(k)];
}
constexpr bool is_osftde(Kind k) { return k == Kind::osftde || k == Kind::osftde_scheduled; }
constexpr bool is_gauss(Kind k) {
  return k == Kind::gauss_m2 || k == Kind::gauss_m1 || k == Kind::gauss_identity || k == Kind::gauss_torque_limit;
}
constexpr bool is_peer(Kind k) { return k == Kind::osf_dart || k == Kind::osf_kdl; }

enum class Robot { planar, panda };
enum class Posture {
  none,                  // tasks only
  task,                  // JointPostureTask<N> as the lowest priority level
  null_space_behaviour,  // NullSpacePosture enabled: projected joint PD, no task inertia
};
constexpr const char* to_string(Robot r) { return r == Robot::planar ? "planar" : "panda"; }
constexpr const char* to_string(Posture p) {
  return p == Posture::none ? "none" : p == Posture::task ? "task" : "null_space_behaviour";
}

struct CaseInfo {
  Kind kind = Kind::osftde;
  Robot robot = Robot::planar;
  Posture posture = Posture::none;
  int n = 0;                   // degrees of freedom
  int k = 0;                   // number of tasks
  std::vector<int> task_dims;  // m_1 .. m_k, in priority order
  // controller:n:k on the planar chains, controller:panda:k on the Panda; k
  // gets a 'b' suffix with the null-space posture behaviour (osftde:panda:2b,
  // gauss_m1:7:1b). --only matches these (harness.cpp).
  std::string label() const {
    return std::string(to_string(kind)) + ":" + (robot == Robot::panda ? std::string("panda") : std::to_string(n)) +
           ":" + std::to_string(k) + (posture == Posture::null_space_behaviour ? "b" : "");
  }
  // The same law on the same robot and tasks (a peer row and its osf row).
  bool same_configuration(const CaseInfo& o) const {
    return robot == o.robot && n == o.n && k == o.k && posture == o.posture;
  }
};

// A fresh controller run over the input table from its start: the torques of
// the steps after `warmup` (n per step) and, on the counting scalar, the
// operations of each of those steps.
struct Replay {
  std::vector<double> torques;
  std::size_t steps = 0;           // steps after the warm-up
  std::size_t singular_steps = 0;  // of those, steps whose status was singular_task
  bool counted = false;            // false: double (or a peer library), no operation counts
  OpCounts total;                  // summed over the steps
  std::uint64_t flops_min = 0, flops_max = 0;  // per step (differ when a data-dependent path iterates)
};

class Case {
 public:
  virtual ~Case() = default;
  virtual const CaseInfo& info() const = 0;
  // steps on the input table, no timing (warm-up, callgrind).
  virtual void run_untimed(std::size_t steps) = 0;
  // steps, each timed on its own; ns[i] = duration of step i. No allocation
  // (by the benchmark; a peer library may allocate inside its step).
  virtual void run_timed(std::int64_t* ns, std::size_t steps) = 0;
  // Largest |torque| commanded in run_timed so far (the input is open loop:
  // OSFTDE's delayed force integrates the mismatch, so this shows whether the
  // clamp at 1e9 ever engaged).
  virtual double max_abs_torque() const = 0;
  virtual Replay replay(std::size_t warmup, std::size_t steps) const = 0;
};
using CaseList = std::vector<std::unique_ptr<Case>>;

// The robots (cases.hpp): planar chains of N equal links, and the 7-DOF Panda.
template <int N>
struct PlanarChainRobot;
struct PandaRobot;

// Append a robot's rows on scalar S (double = timed, Counted = the
// FLOP-counting twins): the prioritised controllers, and the Gauss-principle
// ones. robot_cases.cpp, compiled per robot: twice for the timed rows (one
// family each), once for the counting twins of both.
template <typename S, typename Robot>
void add_cases(CaseList& out);
template <typename S, typename Robot>
void add_gauss_cases(CaseList& out);

// The peers (Panda, k = 1, 2, 2b) after checking the library's model of the
// Panda against ours (no rows if the check fails); return one line for the
// report. dart_peer.cpp / kdl_peer.cpp, compiled only when DART / KDL is found.
std::string add_dart_cases(CaseList& out);
std::string add_kdl_cases(CaseList& out);

// Sink the benchmark writes every torque into, so no step can be optimised away.
extern volatile double g_sink;

}  // namespace bench
