// The URDF generator end to end, as a user runs it: at build time urdf_tool
// exports the built-in models as URDF and imports those files again into model
// headers (tests/CMakeLists.txt); this suite compiles the generated headers and
// compares them with the built-in models, for double and float.
#include <cmath>

#include "osftde/models/panda.hpp"
#include "osftde/models/planar_as_spatial.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/spatial_chain.hpp"
#include "panda_instances.hpp"
#include "osftde_generated/paper_3dof_arm_from_urdf.hpp"
#include "osftde_generated/panda_from_urdf.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::test::max_abs_diff;
using osftde::test::random_vec;

TEST_GROUP(UrdfGenerated){};

TEST(UrdfGenerated, PandaHeaderEqualsTheBuiltInModel) {
  const SpatialChain<double, 7> a = models::panda<double>();
  const SpatialChain<double, 7> b = models::panda_from_urdf<double>();
  for (int i = 0; i < 7; ++i) {
    CHECK(a.type[i] == b.type[i]);
    CHECK(max_abs_diff(a.tree_rotation[i], b.tree_rotation[i]) < 1e-12);
    CHECK(max_abs_diff(a.tree_translation[i], b.tree_translation[i]) < 1e-12);
    CHECK(max_abs_diff(a.axis[i], b.axis[i]) < 1e-12);
    DOUBLES_EQUAL(a.mass[i], b.mass[i], 1e-12);
    CHECK(max_abs_diff(a.com[i], b.com[i]) < 1e-12);
    CHECK(max_abs_diff(a.inertia[i], b.inertia[i]) < 1e-12);
  }
  CHECK(max_abs_diff(a.tool_rotation, b.tool_rotation) < 1e-12);
  CHECK(max_abs_diff(a.tool_translation, b.tool_translation) < 1e-12);
  CHECK(max_abs_diff(a.gravity, b.gravity) < 1e-12);
  std::mt19937 rng(91);
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, 7> q = random_vec<7>(rng, -2, 2), qd = random_vec<7>(rng, -2, 2), qdd = random_vec<7>(rng, -5, 5);
    SpatialKinematics<double, 7> ka, kb;
    forward_kinematics(a, q, ka);
    forward_kinematics(b, q, kb);
    CHECK(max_abs_diff(mass_matrix(a, ka), mass_matrix(b, kb)) < 1e-12);
    CHECK(max_abs_diff(inverse_dynamics(a, ka, qd, qdd), inverse_dynamics(b, kb, qd, qdd)) < 1e-11);
  }
  // The header is a template on Scalar like the built-in one.
  const SpatialChain<float, 7> f = models::panda_from_urdf<float>();
  CHECK(std::abs(f.mass[0] - models::panda<float>().mass[0]) < 1e-6f);
}

TEST(UrdfGenerated, PaperArmHeaderHasThePlanarDynamics) {
  const PlanarChain<double, 3> arm = paper_3dof_arm<double>();
  const SpatialChain<double, 3> s = models::paper_3dof_arm_from_urdf<double>();
  std::mt19937 rng(92);
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, 3> q = random_vec<3>(rng, -kPi, kPi), qd = random_vec<3>(rng, -2, 2);
    PlanarKinematics<double, 3> kp;
    forward_kinematics(arm, q, kp);
    SpatialKinematics<double, 3> ks;
    forward_kinematics(s, q, ks);
    CHECK(max_abs_diff(mass_matrix(s, ks), mass_matrix(arm, kp)) < 1e-12);
    CHECK(max_abs_diff(nonlinear_effects(s, ks, qd), nonlinear_effects(arm, kp, qd)) < 1e-12);
  }
}
