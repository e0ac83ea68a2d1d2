// A random Panda state and what the Gauss-principle tests compute from it
// (shared by test_gauss.cpp and test_gauss_controllers.cpp).
#pragma once

#include <random>

#include "osftde/gauss.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/spatial_chain.hpp"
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

}  // namespace osftde::test
