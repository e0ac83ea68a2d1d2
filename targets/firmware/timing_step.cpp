// The control step inside the HIL timing mode's cycle (timing.hpp): the
// product's shipped OSFTDE configurations, for the drive counts they have.
//   3 drives: the paper's 3-DOF arm, end-effector position + orientation,
//             A_bar^-1 from the offline tool's header (generated::paper_arm);
//   7 drives: the Panda, tool position + orientation + the null-space posture
//             behaviour (bench_cycle's osftde:panda:2b), A_bar^-1 = A(q_rest)^-1
//             (the scale does not change what a step computes, only the values).
// The drives are rotors, not the arm: the step runs on the rest posture plus
// the measured rotor angles (so a posture near rest, away from the Panda's
// stretched singular q = 0), with the measured velocities, and its torque is
// not sent (the rotors get zero): what is timed is the step in the cycle.
#include "timing.hpp"

#include "osftde/controllers/osftde.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/paper_scenario.hpp"
#include "osftde/spatial_chain.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"

namespace osftde::firmware {
namespace {

template <typename Controller>
struct Shipped {
  static constexpr int N = Controller::N;
  Controller controller;
  typename Controller::References refs{};
  Vec<double, N> rest = Vec<double, N>::Zero();

  explicit Shipped(const typename Controller::Config& c) : controller(c) {}

  static void step(void* self, const double* q, const double* qd, double* tau) {
    auto& s = *static_cast<Shipped*>(self);
    JointMeasurement<double, N> m;
    for (int i = 0; i < N; ++i) {
      m.q(i) = s.rest(i) + q[i];
      m.qd(i) = qd[i];
    }
    const StepOutput<double, N> out = s.controller.step(m, s.refs);
    for (int i = 0; i < N; ++i) tau[i] = out.torque(i);
  }
};

using PaperOsftde = OsftdeController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
using PandaOsftde = OsftdeController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask>;

Shipped<PaperOsftde>& paper() {
  static Shipped<PaperOsftde> s = [] {
    const sim::PaperScenarioOptions o;
    PaperOsftde::Config c;
    c.kinematics = paper_3dof_arm<double>();
    c.nominal_inertia_inverse = table_matrix<double, 3>(generated::paper_arm.nominal_inertia_inverse);
    c.period = 1e-3;
    std::get<0>(c.gains).kp.setConstant(o.kp_position);
    std::get<0>(c.gains).kv.setConstant(o.kv_position);
    std::get<1>(c.gains).kp.setConstant(o.kp_orientation);
    std::get<1>(c.gains).kv.setConstant(o.kv_orientation);
    c.torque_limit.setConstant(o.torque_limit);
    Shipped<PaperOsftde> r(c);
    r.rest = o.initial_posture;
    PlanarKinematics<double, 3> kin;
    forward_kinematics(c.kinematics, r.rest, kin);
    const Vec<double, 3> pose = end_effector_pose(kin);  // hold the rest pose
    std::get<0>(r.refs).position = pose.head<2>();
    std::get<1>(r.refs).position = pose.tail<1>();
    return r;
  }();
  return s;
}

Shipped<PandaOsftde>& panda_arm() {
  static Shipped<PandaOsftde> s = [] {
    const sim::GaussScenarioOptions o;
    const SpatialChain<double, 7> model = models::panda<double>();
    SpatialKinematics<double, 7> kin;
    forward_kinematics(model, o.rest_posture, kin);
    PandaOsftde::Config c;
    c.kinematics = model;
    c.nominal_inertia_inverse = mass_matrix(model, kin).inverse();
    c.period = 1e-3;
    std::get<0>(c.gains).kp.setConstant(100.0);
    std::get<0>(c.gains).kv.setConstant(20.0);
    std::get<1>(c.gains).kp.setConstant(100.0);
    std::get<1>(c.gains).kv.setConstant(20.0);
    c.posture.enabled = true;
    c.posture.rest = o.rest_posture;
    c.posture.kp.setConstant(25.0);
    c.posture.kv.setConstant(10.0);
    c.torque_limit = o.torque_limit;
    Shipped<PandaOsftde> r(c);
    r.rest = o.rest_posture;
    std::get<0>(r.refs).position = kin.tool_position;
    std::get<1>(r.refs).position = rotation_vector(kin.tool_rotation);
    return r;
  }();
  return s;
}

}  // namespace

bool shipped_step(int drives, TimingStep& out) {
  if (drives == 3) {
    out = {"osftde paper_3dof (position + orientation)", &Shipped<PaperOsftde>::step, &paper()};
    return true;
  }
  if (drives == 7) {
    out = {"osftde panda (position + orientation + null-space posture)", &Shipped<PandaOsftde>::step, &panda_arm()};
    return true;
  }
  return false;
}

}  // namespace osftde::firmware
