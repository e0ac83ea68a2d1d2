// The benchmark's open-loop step replay (targets/bench_cycle), portable (no
// heap, no I/O, core/ headers only), so that the Cortex-M7 image and the
// host replay exactly what the benchmark times:
//
// Input: joint measurements sampled every L = 1 ms from a smooth periodic
// trajectory around a posture q0, q_j = q0_j + 0.1 rad sin(w t + 0.7 j),
// w = 2 pi / (1024 L) (one period over 1024 samples); references fixed at the
// tasks' values at q0, zero velocity and acceleration. Open loop: the
// measurements are not the response of a plant to the torques, which is all a
// cost benchmark (and a comparison of two builds' torques) needs. Task gains
// K_p = 100 /s^2, K_v = 20 /s, as in the paper scenario; the null-space
// posture behaviour a PD towards q0, K_P0 = 25 /s^2, K_D0 = 10 /s. OSFTDE's
// A_bar = s A(q0), a constant; on the Panda the generated header's
// (osftde_generated/nominal_inertia_panda.hpp, grid and criterion in
// cmake/panda_nominal_inertia.cmake: s = 0.5786, an under-estimate), the same
// A_bar as the Gauss scenario's and the firmware's.
//
// The Panda target configuration (bench_cycle's osftde:panda:2b):
// OsftdeController<SpatialChain<S, 7>, ToolPositionTask, ToolOrientationTask>
// with the null-space posture behaviour, q0 = q_ready, on scalar S; inputs,
// A_bar^-1 and references computed in double and cast to S (as a float
// firmware would receive them).
#pragma once

#include <cmath>
#include <cstddef>
#include <tuple>

#include "osftde/controllers/osftde.hpp"
#include "osftde/linalg.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/spatial_tasks.hpp"
#include "osftde_generated/nominal_inertia_panda.hpp"

namespace osftde::sim {

constexpr std::size_t kReplaySamples = 1024;  // one period of the input; a power of two (index mask)
constexpr double kReplayPeriod = 1e-3;        // L [s]
constexpr double kReplayAmplitude = 0.1;      // [rad]
constexpr double kReplayPhasePerJoint = 0.7;  // [rad]

// Sample s of the input (s taken modulo kReplaySamples).
template <int N>
JointMeasurement<double, N> replay_sample(const Vec<double, N>& q0, std::size_t s) {
  const double w = 2 * kPi / (double(kReplaySamples) * kReplayPeriod);
  const double t = double(s & (kReplaySamples - 1)) * kReplayPeriod;
  JointMeasurement<double, N> m;
  for (int j = 0; j < N; ++j) {
    m.q(j) = q0(j) + kReplayAmplitude * std::sin(w * t + kReplayPhasePerJoint * j);
    m.qd(j) = kReplayAmplitude * w * std::cos(w * t + kReplayPhasePerJoint * j);
  }
  return m;
}

template <typename S, int M>
PositionGains<S, M> replay_task_gains() {
  PositionGains<S, M> g;
  g.kp.setConstant(S(100.0));
  g.kv.setConstant(S(20.0));
  return g;
}

template <typename S, int N>
NullSpacePosture<S, N> replay_null_space_posture(const Vec<double, N>& rest) {
  NullSpacePosture<S, N> p;
  p.enabled = true;
  p.rest = rest.template cast<S>();
  p.kp.setConstant(S(25.0));
  p.kv.setConstant(S(10.0));
  return p;
}

// A_bar^-1 = (s A(q0))^-1 of a model in double (Cholesky; NaN if A is not SPD).
template <typename Model, int N = Model::dof>
Mat<double, N, N> replay_nominal_inertia_inverse(const Model& model, const Vec<double, N>& q0, double scale) {
  typename model_traits<Model>::Context c{};
  update_task_context(model, q0, Vec<double, N>::Zero().eval(), false, c);
  const Mat<double, N, N> a = scale * mass_matrix(model, c.kin);
  Mat<double, N, N> a_inv;
  spd_inverse<double, N>(a, a_inv);
  return a_inv;
}

// q_ready = (0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4)
inline Vec<double, 7> panda_ready_posture() {
  return (Vec<double, 7>() << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4).finished();
}
// The Panda's A_bar^-1 (exact model), as the offline tool wrote it.
inline Mat<double, 7, 7> panda_nominal_inertia_inverse() {
  return table_matrix<double, 7>(generated::panda.nominal_inertia_inverse);
}

template <typename S>
using PandaTargetOsftde = OsftdeController<SpatialChain<S, 7>, ToolPositionTask, ToolOrientationTask>;

// The Panda target step replayed: step(s) feeds sample s to the controller.
template <typename S>
class PandaTargetReplay {
 public:
  using Controller = PandaTargetOsftde<S>;

  PandaTargetReplay() : controller_(config()) {
    const SpatialChain<double, 7> model = models::panda<double>();
    typename model_traits<SpatialChain<double, 7>>::Context c{};
      update_task_context(model, q0_, Vec<double, 7>::Zero().eval(), false, c);
    std::get<0>(refs_).position = ToolPositionTask::value(c).template cast<S>();
    std::get<1>(refs_).position = ToolOrientationTask::value(c).template cast<S>();
  }

  bool valid() const { return controller_.nominal_inertia_valid(); }

  // Sample s of the input on scalar S.
  JointMeasurement<S, 7> sample(std::size_t s) const {
    const JointMeasurement<double, 7> m = replay_sample<7>(q0_, s);
    JointMeasurement<S, 7> ms;
    ms.q = m.q.template cast<S>();
    ms.qd = m.qd.template cast<S>();
    return ms;
  }
  StepOutput<S, 7> step(const JointMeasurement<S, 7>& m) { return controller_.step(m, refs_); }

 private:
  static typename Controller::Config config() {
    const Vec<double, 7> q0 = panda_ready_posture();
    typename Controller::Config c{};
    c.kinematics = models::panda<S>();
    c.nominal_inertia_inverse = panda_nominal_inertia_inverse().template cast<S>();
    c.period = S(kReplayPeriod);
    c.gains = std::make_tuple(replay_task_gains<S, ToolPositionTask::dim>(),
                              replay_task_gains<S, ToolOrientationTask::dim>());
    c.torque_limit.setConstant(S(1e9));  // open loop: keep the clamp from engaging
    c.posture = replay_null_space_posture<S, 7>(q0);
    return c;
  }

  Vec<double, 7> q0_ = panda_ready_posture();
  Controller controller_;
  typename Controller::References refs_{};
};

}  // namespace osftde::sim
