// A random Panda state and what the Gauss-principle tests compute from it
// (shared by test_gauss.cpp, test_gauss_controllers.cpp and test_contact_controllers.cpp).
#pragma once

#include <random>

#include "osftde/gauss.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/reference.hpp"
#include "osftde/spatial_chain.hpp"
#include "osftde/step_types.hpp"
#include "panda_instances.hpp"
#include "test_util.hpp"

namespace osftde::test {

inline constexpr GaussMetric kMetrics[] = {GaussMetric::inverse_inertia_squared, GaussMetric::inverse_inertia,
                                           GaussMetric::identity, GaussMetric::inverse_torque_limit};

struct PandaState {
  SpatialChain<double, 7> model = models::panda<double>();
  SpatialKinematics<double, 7> kin;
  Vec<double, 7> q, qd;
  Mat<double, 7, 7> inertia, inertia_inverse;
  Vec<double, 7> c_plus_g;
  Mat<double, 6, 7> jacobian;
  Vec<double, 6> jdot_qdot;

  explicit PandaState(std::mt19937& rng) {
    q = random_vec<7>(rng, -1.2, 1.2);
    q(3) = -1.0 - 0.8 * (q(3) + 1.2) / 2.4;  // elbow bent, away from the stretched singularity
    qd = random_vec<7>(rng, -1.0, 1.0);
    forward_kinematics(model, q, kin);
    inertia = mass_matrix(model, kin);
    inertia_inverse = inertia.inverse();
    c_plus_g = nonlinear_effects(model, kin, qd);
    jacobian = tool_jacobian(model, kin);
    jdot_qdot = tool_jdot_qdot(model, kin, qd);
  }
};

inline const Vec<double, 7> kPandaTorqueLimit = (Vec<double, 7>() << 87, 87, 87, 87, 12, 12, 12).finished();

// The tool-position gains of the Gauss and contact tests.
inline PositionGains<double, 3> position_gains() {
  PositionGains<double, 3> g;
  g.kp.setConstant(100.0);
  g.kv.setConstant(20.0);
  return g;
}

// The state's joint positions and velocities as the controllers receive them.
inline JointMeasurement<double, 7> measurement_of(const PandaState& s) {
  JointMeasurement<double, 7> m;
  m.q = s.q;
  m.qd = s.qd;
  return m;
}

// A tool-position reference near the state's tool point (three draws of rng).
inline TaskReference<double, 3> some_tool_reference(std::mt19937& rng, const PandaState& s) {
  TaskReference<double, 3> r;
  r.position = s.kin.tool_position + random_vec<3>(rng, -0.02, 0.02);
  r.velocity = random_vec<3>(rng, -0.1, 0.1);
  r.acceleration = random_vec<3>(rng, -0.5, 0.5);
  return r;
}

}  // namespace osftde::test
