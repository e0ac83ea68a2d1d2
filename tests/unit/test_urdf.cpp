// URDF in and out (osftde::urdf): round trips of the built-in models, the
// folding of fixed joints against an independently built chain in which every
// fixed joint is a joint held at zero, and every error case.
#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "osftde/models/panda.hpp"
#include "osftde/models/planar_as_spatial.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/urdf_model.hpp"
#include "osftde/spatial_chain.hpp"
#include "panda_instances.hpp"
#include "test_util.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using osftde::sim::ChainDescription;
using osftde::sim::UrdfImportOptions;
using osftde::test::max_abs_diff;
using osftde::test::random_vec;

namespace {
const std::string data_dir = OSFTDE_TEST_DATA_DIR;

template <int N>
double max_param_diff(const SpatialChain<double, N>& a, const SpatialChain<double, N>& b) {
  double d = 0;
  for (int i = 0; i < N; ++i) {
    if (a.type[i] != b.type[i]) return 1e9;
    d = std::max({d, max_abs_diff(a.tree_rotation[i], b.tree_rotation[i]),
                  max_abs_diff(a.tree_translation[i], b.tree_translation[i]), max_abs_diff(a.axis[i], b.axis[i]),
                  std::abs(a.mass[i] - b.mass[i]), max_abs_diff(a.com[i], b.com[i]),
                  max_abs_diff(a.inertia[i], b.inertia[i])});
  }
  return std::max({d, max_abs_diff(a.tool_rotation, b.tool_rotation),
                   max_abs_diff(a.tool_translation, b.tool_translation), max_abs_diff(a.gravity, b.gravity)});
}

// Mass matrix and inverse dynamics of two chains agree at random states.
template <int N>
double max_dynamics_diff(const SpatialChain<double, N>& a, const SpatialChain<double, N>& b, unsigned seed) {
  std::mt19937 rng(seed);
  double d = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, N> q = random_vec<N>(rng, -2, 2), qd = random_vec<N>(rng, -2, 2), qdd = random_vec<N>(rng, -5, 5);
    SpatialKinematics<double, N> ka, kb;
    forward_kinematics(a, q, ka);
    forward_kinematics(b, q, kb);
    d = std::max({d, max_abs_diff(mass_matrix(a, ka), mass_matrix(b, kb)),
                  max_abs_diff(inverse_dynamics(a, ka, qd, qdd), inverse_dynamics(b, kb, qd, qdd)),
                  max_abs_diff(ka.tool_position, kb.tool_position), max_abs_diff(ka.tool_rotation, kb.tool_rotation)});
  }
  return d;
}

Mat3<double> rpy(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Vec3<double>::UnitZ()) * Eigen::AngleAxisd(p, Vec3<double>::UnitY()) *
          Eigen::AngleAxisd(r, Vec3<double>::UnitX()))
      .toRotationMatrix();
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A small URDF for the error cases: base -> j1 (type) -> l1 -> j2 (revolute) -> l2.
std::string two_joint_urdf(const std::string& j1_type = "revolute", const std::string& l1_inertial = "DEFAULT",
                           const std::string& j1_axis = "0 0 1", const std::string& extra = "") {
  const std::string inertial =
      "<inertial><origin xyz='0 0 0.1' rpy='0 0 0'/><mass value='1'/>"
      "<inertia ixx='0.01' ixy='0' ixz='0' iyy='0.01' iyz='0' izz='0.005'/></inertial>";
  const std::string limit = "<limit lower='-1' upper='1' effort='10' velocity='1'/>";
  return "<robot name='r'><link name='base'/>"
         "<joint name='j1' type='" + j1_type + "'><parent link='base'/><child link='l1'/>"
         "<axis xyz='" + j1_axis + "'/>" + limit + "</joint>"
         "<link name='l1'>" + (l1_inertial == "DEFAULT" ? inertial : l1_inertial) + "</link>"
         "<joint name='j2' type='revolute'><parent link='l1'/><child link='l2'/><origin xyz='0 0 0.2'/>"
         "<axis xyz='0 1 0'/>" + limit + "</joint>"
         "<link name='l2'>" + inertial + "</link>" + extra + "</robot>";
}

std::string inertial_with(const std::string& mass, const std::string& ixx, const std::string& iyy,
                          const std::string& izz, const std::string& ixy = "0") {
  return "<inertial><mass value='" + mass + "'/><inertia ixx='" + ixx + "' ixy='" + ixy + "' ixz='0' iyy='" + iyy +
         "' iyz='0' izz='" + izz + "'/></inertial>";
}

std::string import_error(const std::string& xml, const UrdfImportOptions& o = {}) {
  const auto r = sim::chain_from_urdf_string(xml, o);
  return r.ok() ? std::string("(no error)") : r.error;
}

// tests/data/fixed_joints.urdf built by hand without folding: each fixed joint
// is a revolute joint held at q = 0, and the camera (fixed to link2, off the
// path) is inserted into the serial chain with j3's origin re-expressed in its
// frame. Movable joints are 1 (j1), 3 (j2) and 5 (j3).
SpatialChain<double, 7> fixture_unfolded() {
  SpatialChain<double, 7> m;
  auto set = [&](int i, JointType t, const Mat3<double>& r, const Vec3<double>& p, const Vec3<double>& axis, double mass,
                 const Vec3<double>& com, const Mat3<double>& inertia_rpy, const Mat3<double>& inertia) {
    m.type[i] = t;
    m.tree_rotation[i] = r;
    m.tree_translation[i] = p;
    m.axis[i] = axis;
    m.mass[i] = mass;
    m.com[i] = com;
    m.inertia[i] = inertia_rpy * inertia * inertia_rpy.transpose();
  };
  const Vec3<double> z = Vec3<double>::UnitZ();
  const Mat3<double> id = Mat3<double>::Identity();
  Mat3<double> i1, i2, ih;
  i1 << 0.02, 0.001, -0.002, 0.001, 0.025, 0.0015, -0.002, 0.0015, 0.015;
  i2 << 0.002, 0.0003, 0, 0.0003, 0.012, 0, 0, 0, 0.012;
  ih << 0.003, 0.0002, 0, 0.0002, 0.002, -0.0001, 0, -0.0001, 0.0025;
  const Mat3<double> cam_r = rpy(1.0, 0, 0);
  const Vec3<double> cam_p(0.05, 0.04, 0.02);
  set(0, JointType::revolute, rpy(0, 0, 0.5), Vec3<double>(0.1, -0.2, 0.05), z, 5, Vec3<double>(0, 0, 0.02), id,
      0.1 * id);
  set(1, JointType::revolute, id, Vec3<double>(0, 0, 0.2), z, 2.0, Vec3<double>(0.01, 0.02, 0.1), rpy(0.2, -0.1, 0.3),
      i1);
  set(2, JointType::revolute, rpy(0.3, 0.2, 0.1), Vec3<double>(0, 0.05, 0.3), z, 0.5, Vec3<double>(0, 0, 0.05), id,
      Vec3<double>(0.001, 0.001, 0.0005).asDiagonal());
  set(3, JointType::revolute, rpy(0, kPi / 2, 0), Vec3<double>(0.1, 0, 0), Vec3<double>::UnitY(), 1.5,
      Vec3<double>(0.15, 0, 0), id, i2);
  set(4, JointType::revolute, cam_r, cam_p, z, 0.2, Vec3<double>(0.01, 0, 0), rpy(0, 0.4, 0),
      Vec3<double>(0.0002, 0.0003, 0.0004).asDiagonal());
  set(5, JointType::prismatic, cam_r.transpose() * rpy(0, 0, 0.2),
      cam_r.transpose() * (Vec3<double>(0.3, 0, 0) - cam_p), Vec3<double>(1, 1, 0).normalized(), 0.8,
      Vec3<double>(0.05, 0, 0), id, Vec3<double>(0.001, 0.002, 0.002).asDiagonal());
  set(6, JointType::revolute, rpy(0, 0, -0.4), Vec3<double>(0.1, 0, 0), z, 0.7, Vec3<double>(0.02, 0.01, 0.03),
      rpy(0.5, 0.1, -0.2), ih);
  m.tool_translation = Vec3<double>(0, 0, 0.12);
  return m;
}
}  // namespace

TEST_GROUP(Urdf){};

TEST(Urdf, PandaRoundTripKeepsEveryParameterAndTheDynamics) {
  const SpatialChain<double, 7> panda = models::panda<double>();
  const ChainDescription out = sim::chain_from_spatial(panda, "panda_", "panda");
  const std::string xml = sim::urdf_from_chain(out);
  CHECK(contains(xml, "<link name=\"panda_link3\">"));
  const auto in = sim::chain_from_urdf_string(xml);
  CHECK_TRUE_TEXT(in.ok(), in.error.c_str());
  STRCMP_EQUAL("panda_link0", in.value.base_link.c_str());
  STRCMP_EQUAL("panda_tool", in.value.tip_link.c_str());
  STRCMP_EQUAL("panda_joint4", in.value.joints[3].name.c_str());
  const auto back = sim::to_spatial_chain<7>(in.value);
  CHECK_TRUE_TEXT(back.ok(), back.error.c_str());
  CHECK(max_param_diff(panda, back.value) < 1e-12);
  CHECK(max_dynamics_diff(panda, back.value, 81) < 1e-12);
  // A chain of the wrong size is refused, naming the links.
  const auto wrong = sim::to_spatial_chain<6>(in.value);
  CHECK_FALSE(wrong.ok());
  CHECK(contains(wrong.error, "'panda_link0' -> 'panda_tool' has 7 movable joints"));
}

TEST(Urdf, FixedJointsFoldToTheSameDynamicsAsTheUnfoldedChain) {
  UrdfImportOptions o;
  o.tip_link = "tcp";
  const auto in = sim::chain_from_urdf_file(data_dir + "/fixed_joints.urdf", o);
  CHECK_TRUE_TEXT(in.ok(), in.error.c_str());
  const ChainDescription& c = in.value;
  LONGS_EQUAL(3, c.joints.size());
  STRCMP_EQUAL("world", c.base_link.c_str());
  STRCMP_EQUAL("tcp", c.tip_link.c_str());
  STRCMP_EQUAL("tcp_joint", c.tool_joint.c_str());
  STRCMP_EQUAL("j2", c.joints[1].name.c_str());
  CHECK(c.joints[2].type == JointType::prismatic);
  CHECK(c.joints[0].limits.present && c.joints[0].limits.upper == 2.5);
  CHECK_FALSE(c.joints[1].limits.present);  // continuous
  DOUBLES_EQUAL(1.0, c.joints[1].axis.norm(), 1e-15);
  // Moving masses: link1 + link1b, link2 + camera, link3 + hand; base and finger left out.
  DOUBLES_EQUAL(2.5, c.joints[0].mass, 1e-15);
  DOUBLES_EQUAL(1.7, c.joints[1].mass, 1e-15);
  DOUBLES_EQUAL(1.5, c.joints[2].mass, 1e-15);
  LONGS_EQUAL(1, c.warnings.size());
  CHECK(contains(c.warnings[0], "finger_joint"));

  const auto folded = sim::to_spatial_chain<3>(c);
  CHECK_TRUE_TEXT(folded.ok(), folded.error.c_str());
  const SpatialChain<double, 7> unfolded = fixture_unfolded();
  std::mt19937 rng(82);
  const int movable[3] = {1, 3, 5};
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, 3> q = random_vec<3>(rng, -2, 2), qd = random_vec<3>(rng, -2, 2), qdd = random_vec<3>(rng, -5, 5);
    Vec<double, 7> q7 = Vec<double, 7>::Zero(), qd7 = Vec<double, 7>::Zero(), qdd7 = Vec<double, 7>::Zero();
    for (int i = 0; i < 3; ++i) {
      q7(movable[i]) = q(i);
      qd7(movable[i]) = qd(i);
      qdd7(movable[i]) = qdd(i);
    }
    SpatialKinematics<double, 3> k3;
    SpatialKinematics<double, 7> k7;
    forward_kinematics(folded.value, q, k3);
    forward_kinematics(unfolded, q7, k7);
    CHECK(max_abs_diff(k3.tool_position, k7.tool_position) < 1e-12);
    CHECK(max_abs_diff(k3.tool_rotation, k7.tool_rotation) < 1e-12);
    const Mat<double, 3, 3> a3 = mass_matrix(folded.value, k3);
    const Mat<double, 7, 7> a7 = mass_matrix(unfolded, k7);
    const Vec<double, 3> tau3 = inverse_dynamics(folded.value, k3, qd, qdd);
    const Vec<double, 7> tau7 = inverse_dynamics(unfolded, k7, qd7, qdd7);
    for (int i = 0; i < 3; ++i) {
      DOUBLES_EQUAL(tau7(movable[i]), tau3(i), 1e-12);
      for (int j = 0; j < 3; ++j) DOUBLES_EQUAL(a7(movable[i], movable[j]), a3(i, j), 1e-12);
    }
  }
}

TEST(Urdf, ImportExportImportIsAFixedPoint) {
  UrdfImportOptions o;
  o.tip_link = "tcp";
  const auto first = sim::chain_from_urdf_file(data_dir + "/fixed_joints.urdf", o);
  CHECK_TRUE_TEXT(first.ok(), first.error.c_str());
  const std::string xml1 = sim::urdf_from_chain(first.value);
  const auto second = sim::chain_from_urdf_string(xml1);  // default tip: the exported chain does not branch
  CHECK_TRUE_TEXT(second.ok(), second.error.c_str());
  const auto third = sim::chain_from_urdf_string(sim::urdf_from_chain(second.value));
  CHECK_TRUE_TEXT(third.ok(), third.error.c_str());
  for (const ChainDescription* c : {&second.value, &third.value}) {
    STRCMP_EQUAL(first.value.base_link.c_str(), c->base_link.c_str());
    STRCMP_EQUAL(first.value.tip_link.c_str(), c->tip_link.c_str());
    STRCMP_EQUAL(first.value.tool_joint.c_str(), c->tool_joint.c_str());
    LONGS_EQUAL(first.value.joints.size(), c->joints.size());
    for (std::size_t i = 0; i < c->joints.size(); ++i) {
      STRCMP_EQUAL(first.value.joints[i].name.c_str(), c->joints[i].name.c_str());
      STRCMP_EQUAL(first.value.joints[i].link.c_str(), c->joints[i].link.c_str());
      CHECK(first.value.joints[i].limits.present == c->joints[i].limits.present);
      DOUBLES_EQUAL(first.value.joints[i].limits.lower, c->joints[i].limits.lower, 0);
      DOUBLES_EQUAL(first.value.joints[i].limits.velocity, c->joints[i].limits.velocity, 0);
    }
    CHECK(max_param_diff(sim::to_spatial_chain<3>(first.value).value, sim::to_spatial_chain<3>(*c).value) < 1e-12);
  }
}

TEST(Urdf, PlanarModelsExportAndImportWithThePlanarDynamics) {
  const PlanarChain<double, 3> arm = paper_3dof_arm<double>();
  const auto out = sim::builtin_chain("paper_3dof_arm", "arm_");
  CHECK_TRUE_TEXT(out.ok(), out.error.c_str());
  const auto in = sim::chain_from_urdf_string(sim::urdf_from_chain(out.value));
  CHECK_TRUE_TEXT(in.ok(), in.error.c_str());
  const auto s = sim::to_spatial_chain<3>(in.value);
  CHECK_TRUE_TEXT(s.ok(), s.error.c_str());
  // URDF's gravity is along -z: the planar model's -y is carried by a rotated base.
  CHECK(max_abs_diff(s.value.gravity, Vec3<double>(0, 0, -9.81)) < 1e-15);
  std::mt19937 rng(83);
  for (int trial = 0; trial < 10; ++trial) {
    const Vec<double, 3> q = random_vec<3>(rng, -kPi, kPi), qd = random_vec<3>(rng, -2, 2), qdd = random_vec<3>(rng, -5, 5);
    PlanarKinematics<double, 3> kp;
    forward_kinematics(arm, q, kp);
    SpatialKinematics<double, 3> ks;
    forward_kinematics(s.value, q, ks);
    CHECK(max_abs_diff(mass_matrix(s.value, ks), mass_matrix(arm, kp)) < 1e-12);
    CHECK(max_abs_diff(inverse_dynamics(s.value, ks, qd, qdd), inverse_dynamics(arm, kp, qd, qdd)) < 1e-12);
  }
  // planar_12: 12 links of 0.125 m, against the planar model directly.
  const auto p12 = sim::builtin_chain("planar_12", "p_");
  CHECK_TRUE_TEXT(p12.ok(), p12.error.c_str());
  const auto s12 = sim::to_spatial_chain<12>(sim::chain_from_urdf_string(sim::urdf_from_chain(p12.value)).value);
  CHECK_TRUE_TEXT(s12.ok(), s12.error.c_str());
  const PlanarChain<double, 12> chain12 = uniform_rod_chain<double, 12>(0.125, 1.0);
  const Vec<double, 12> q = random_vec<12>(rng, -1, 1);
  PlanarKinematics<double, 12> kp;
  forward_kinematics(chain12, q, kp);
  SpatialKinematics<double, 12> ks;
  forward_kinematics(s12.value, q, ks);
  CHECK(max_abs_diff(mass_matrix(s12.value, ks), mass_matrix(chain12, kp)) < 1e-12);
  CHECK(max_abs_diff(gravity_torque(s12.value, ks), gravity_torque(chain12, kp)) < 1e-11);
  CHECK_FALSE(sim::builtin_chain("planar_13", "p_").ok());
  CHECK_FALSE(sim::builtin_chain("planar_1", "p_").ok());
}

TEST(Urdf, GeneratedHeaderNamesItsSourceAndKeepsFullPrecision) {
  auto c = sim::chain_from_spatial(models::panda<double>(), "panda_", "panda");
  c.source = "panda.urdf";
  const auto h = sim::model_header_from_chain(c, "panda_imported");
  CHECK_TRUE_TEXT(h.ok(), h.error.c_str());
  CHECK(contains(h.value, "#pragma once"));
  CHECK(contains(h.value, "#include \"osftde/spatial_chain.hpp\""));
  CHECK(contains(h.value, "namespace osftde::models {"));
  CHECK(contains(h.value, "template <typename Scalar = double>\nSpatialChain<Scalar, 7> panda_imported() {"));
  CHECK(contains(h.value, "from panda.urdf"));
  CHECK(contains(h.value, "base link 'panda_link0', tip link 'panda_tool'"));
  CHECK(contains(h.value, "Scalar(4.9706840000000003)"));  // %.17g of the link 1 mass
  CHECK_FALSE(sim::model_header_from_chain(c, "1panda").ok());
  CHECK_FALSE(sim::model_header_from_chain(c, "panda-x").ok());
}

TEST(Urdf, TheTwoJointFixtureImportsCleanly) {  // the positive control of the error cases below
  const auto r = sim::chain_from_urdf_string(two_joint_urdf());
  CHECK_TRUE_TEXT(r.ok(), r.error.c_str());
  LONGS_EQUAL(2, r.value.joints.size());
  CHECK(r.value.warnings.empty());
}

TEST(Urdf, MalformedXmlIsAnErrorWithItsPosition) {
  CHECK(contains(import_error("<robot name='r'><link name='a'>"), "malformed XML: Error reading Element value. "
                                                                   "(unexpected end of the document)"));
  CHECK(contains(import_error("<robot name='r'>\n<link name='a'></lnk></robot>"), "malformed XML at line 2"));
  CHECK(contains(import_error(""), "malformed XML: Error document empty."));
  const auto f = sim::chain_from_urdf_file(data_dir + "/malformed.urdf");
  CHECK_FALSE(f.ok());
  CHECK(contains(f.error, "malformed.urdf: malformed XML at line 5"));
  CHECK(contains(import_error("<robt/>"), "no <robot> element"));
  CHECK(contains(sim::chain_from_urdf_file(data_dir + "/no_such_file.urdf").error, "no_such_file.urdf: cannot be read"));
  // What urdfdom itself finds is passed on with its words.
  const std::string no_limit = "<robot name='r'><link name='a'/><link name='b'><inertial><mass value='1'/>"
                               "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial></link>"
                               "<joint name='jx' type='revolute'><parent link='a'/><child link='b'/></joint></robot>";
  const std::string e = import_error(no_limit);
  CHECK_TEXT(contains(e, "urdfdom: ") && contains(e, "[jx]") && contains(e, "limits"), e.c_str());
}

TEST(Urdf, MissingInertialOnAMovingLinkIsAnError) {
  STRCMP_EQUAL("link 'l1': no <inertial>", import_error(two_joint_urdf("revolute", "")).c_str());
}

TEST(Urdf, LoopsAndSecondParentsAreErrors) {
  // A pure loop: urdfdom would only say it finds no root.
  const std::string loop = "<robot name='r'><link name='a'/><link name='b'/>"
                           "<joint name='ja' type='fixed'><parent link='a'/><child link='b'/></joint>"
                           "<joint name='jb' type='fixed'><parent link='b'/><child link='a'/></joint></robot>";
  CHECK_TEXT(contains(import_error(loop), "kinematic loop through link 'a'"), import_error(loop).c_str());
  // A second parent (urdfdom accepts it and silently keeps one of the two).
  const std::string two_parents = two_joint_urdf(
      "revolute", "DEFAULT", "0 0 1", "<joint name='j3' type='fixed'><parent link='base'/><child link='l2'/></joint>");
  CHECK(contains(import_error(two_parents), "link 'l2': two parents (joints 'j2' and 'j3')"));
  const std::string self = two_joint_urdf(
      "revolute", "DEFAULT", "0 0 1", "<joint name='j3' type='fixed'><parent link='l2'/><child link='l2'/></joint>");
  CHECK(contains(import_error(self), "joint 'j3': kinematic loop"));
  CHECK(contains(import_error(two_joint_urdf("revolute", "DEFAULT", "0 0 1", "<link name='l1'/>")),
                 "link 'l1': defined twice"));
}

TEST(Urdf, MoreMovableJointsThanTheFirmwareMaximumIsAnError) {
  const auto p = sim::builtin_chain("planar_12", "p_");
  const std::string xml12 = sim::urdf_from_chain(p.value);
  CHECK(sim::chain_from_urdf_string(xml12).ok());  // 12 = the default maximum
  UrdfImportOptions o;
  o.max_dof = 11;
  CHECK(contains(import_error(xml12, o), "chain 'p_link0' -> 'p_tool': 12 movable joints, more than the maximum of 11"));
  // 13 joints by appending one to the exported 12.
  std::string xml13 = xml12;
  const std::string tail =
      "<joint name='p_joint13' type='continuous'><parent link='p_tool'/><child link='p_link13'/><axis xyz='0 0 1'/>"
      "</joint><link name='p_link13'><inertial><mass value='1'/><inertia ixx='0.01' ixy='0' ixz='0' iyy='0.01' iyz='0'"
      " izz='0.01'/></inertial></link></robot>";
  xml13.replace(xml13.rfind("</robot>"), 8, tail);
  CHECK(contains(import_error(xml13), "13 movable joints, more than the maximum of 12"));
}

TEST(Urdf, UnsupportedJointTypesAreErrors) {
  CHECK(contains(import_error(two_joint_urdf("floating")), "joint 'j1': type floating is not supported"));
  CHECK(contains(import_error(two_joint_urdf("planar")), "joint 'j1': type planar is not supported"));
}

TEST(Urdf, NonPhysicalMassAndInertiaAreErrors) {
  CHECK(contains(import_error(two_joint_urdf("revolute", inertial_with("0", "0.01", "0.01", "0.01"))),
                 "link 'l1': mass 0"));
  CHECK(contains(import_error(two_joint_urdf("revolute", inertial_with("-1", "0.01", "0.01", "0.01"))),
                 "link 'l1': mass -1"));
  CHECK(contains(import_error(two_joint_urdf("revolute", inertial_with("1", "0.01", "0.01", "-0.01"))),
                 "link 'l1': inertia is not positive definite"));
  CHECK(contains(import_error(two_joint_urdf("revolute", inertial_with("1", "0.01", "0.01", "0.01", "0.02"))),
                 "link 'l1': inertia is not positive definite"));
  CHECK(contains(import_error(two_joint_urdf("revolute", inertial_with("1", "0.01", "0.01", "0.03"))),
                 "link 'l1': inertia violates the triangle inequality"));
  // A lamina (I_xx + I_yy = I_zz) is physical and accepted.
  CHECK(sim::chain_from_urdf_string(two_joint_urdf("revolute", inertial_with("1", "0.01", "0.02", "0.03"))).ok());
  // A fixed link's negative mass is refused too.
  const std::string fixed_bad = two_joint_urdf(
      "revolute", "DEFAULT", "0 0 1",
      "<joint name='j3' type='fixed'><parent link='l2'/><child link='l3'/></joint><link name='l3'>" +
          inertial_with("-0.5", "0.01", "0.01", "0.01") + "</link>");
  CHECK(contains(import_error(fixed_bad), "link 'l3': mass -0.5"));
}

TEST(Urdf, ZeroAxisIsAnError) {
  CHECK(contains(import_error(two_joint_urdf("revolute", "DEFAULT", "0 0 0")), "joint 'j1': zero <axis>"));
}

TEST(Urdf, BranchesAndLinkNamesAreChecked) {
  const std::string file = data_dir + "/fixed_joints.urdf";
  const auto branch = sim::chain_from_urdf_file(file);
  CHECK_FALSE(branch.ok());
  CHECK(contains(branch.error, "link 'link2': the tree branches here (child links 'camera', 'link3')"));
  UrdfImportOptions o;
  o.tip_link = "nope";
  CHECK(contains(sim::chain_from_urdf_file(file, o).error, "tip link 'nope': not found"));
  o.tip_link = "tcp";
  o.base_link = "nope";
  CHECK(contains(sim::chain_from_urdf_file(file, o).error, "base link 'nope': not found"));
  o.base_link = "link3";
  o.tip_link = "link2";
  CHECK(contains(sim::chain_from_urdf_file(file, o).error, "tip link 'link2': not below base link 'link3'"));
  // A sub-chain: base link2, tip hand (j3 only, the hand's mass merged, no tool).
  o.base_link = "link2";
  o.tip_link = "link3";
  const auto sub = sim::chain_from_urdf_file(file, o);
  CHECK_TRUE_TEXT(sub.ok(), sub.error.c_str());
  LONGS_EQUAL(1, sub.value.joints.size());
  DOUBLES_EQUAL(1.5, sub.value.joints[0].mass, 1e-15);
  CHECK(sub.value.tool_joint.empty());
  o.tip_link = "camera";  // only fixed joints
  CHECK(contains(sim::chain_from_urdf_file(file, o).error, "no movable joint between base link 'link2'"));
}
