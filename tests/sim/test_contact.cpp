// The plant's contact with a plane and the flange's force/torque sensor
// (sim/contact.hpp, sim/force_sensing.hpp, rigid_body_plant.hpp), each against
// an independent computation: the static depth F/k, the conservation of
// mechanical + elastic energy through impacts (which also checks that the
// contact Jacobian is the one of the contact point: a wrong J_c^T does work),
// the coefficient of restitution of the clamped spring-damper (Schwager and
// Poeschel's closed form, evaluated here from the free oscillator's solution),
// Coulomb's law in stick and slip, the sensor's statistics, filter and frame,
// and the sub-step rule.
//
// The point mass: a Cartesian gantry (three prismatic joints x, y, z, all the
// mass on the last link), so that M = m I exactly and the tool point is q.
#include <cmath>
#include <limits>

#include "osftde/models/panda.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/planar_plant.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;

namespace {

using Gantry = SpatialChain<double, 3>;
using PointPlant = sim::RigidBodyPlant<Gantry>;
using PandaPlant = sim::SpatialPlant<double, 7>;
using ArmPlant = sim::PlanarPlant<double, 3>;

Gantry point_mass(double m, double g) {
  Gantry c;
  for (int i = 0; i < 3; ++i) {
    c.type[i] = JointType::prismatic;
    c.tree_rotation[i].setIdentity();
    c.tree_translation[i].setZero();
    c.axis[i] = Vec3<double>::Unit(i);
    c.mass[i] = i == 2 ? m : 0.0;
    c.com[i].setZero();
    c.inertia[i].setZero();
  }
  c.gravity = Vec3<double>(0, 0, -g);
  return c;
}

// A table z = 0 (normal +z) with the given stiffness and damping ratio on mass m.
sim::ContactModel<double> table(double k, double zeta, double m) {
  sim::ContactModel<double> c;
  c.enabled = true;
  c.stiffness = k;
  c.damping = 2.0 * zeta * std::sqrt(k * m);
  c.min_apparent_mass = m;
  return c;
}

PointPlant::Config point_config(double m, double g, const sim::ContactModel<double>& contact, int substeps) {
  PointPlant::Config c;
  c.model = point_mass(m, g);
  c.contact = contact;
  c.substeps = substeps;
  return c;
}

double total_energy(const PointPlant& p) { return p.energy() + p.contact_energy(); }

// q-dot^T A q-dot / 2, the scale of the energy that changes form in a run.
template <typename Plant>
double kinetic_energy(const Plant& p) {
  typename Plant::Kinematics kin;
  forward_kinematics(p.config().model, p.q(), kin);
  return 0.5 * p.qd().dot(mass_matrix(p.config().model, kin) * p.qd());
}

// e of the clamped linear spring-damper m x'' + c x' + k x = 0 from contact at
// speed v0, from its free solution x = (v0/w) e^(-beta t) sin(w t): the force
// k x + c x' vanishes first at w t_c = pi - atan2(2 beta w, w^2 - beta^2),
// and the exit speed is then |x'(t_c)| (no force after it).
double restitution_closed_form(double k, double c, double m) {
  const double w0 = std::sqrt(k / m), beta = c / (2 * m), w = std::sqrt(w0 * w0 - beta * beta);
  const double tc = (kPi - std::atan2(2 * beta * w, w * w - beta * beta)) / w;
  const double e = std::exp(-beta * tc) * std::abs(std::cos(w * tc) - beta / w * std::sin(w * tc));
  // Schwager and Poeschel's form, e = exp(-beta t_c): the bracket is -1 at t_c.
  DOUBLES_EQUAL(std::exp(-beta * tc), e, 1e-12);
  return e;
}

// The point mass, no gravity, from just above the table at v0 downwards:
// the speed upwards once it has left the table.
// `stated_mass`: the config's bound of the apparent mass (default: the true m).
double measured_restitution(double k, double zeta, double m, int substeps, double stated_mass = 0.0,
                            double z0 = 1e-4) {
  sim::ContactModel<double> c = table(k, zeta, m);
  if (stated_mass > 0.0) c.min_apparent_mass = stated_mass;
  PointPlant p(point_config(m, 0.0, c, substeps));
  if (p.contact_error() != sim::ContactError::ok) return -2.0;
  const double v0 = 0.5;
  p.reset(Vec3<double>(0, 0, z0), Vec3<double>(0, 0, -v0));
  bool touched = false;
  for (int i = 0; i < 1000; ++i) {
    p.step(Vec3<double>::Zero());
    if (p.contact().force.touching) touched = true;
    if (touched && !p.contact().force.touching) return p.qd()(2) / v0;
  }
  return -1.0;
}

}  // namespace

TEST_GROUP(Contact){};

// ----- the sub-step rule -------------------------------------------------------------------

TEST(Contact, SubstepRuleIsTheFastestEigenvalueOverTheta) {
  // k = 1e5 N/m on 0.5 kg undamped: w0 = 447.2 rad/s, L w0 / 0.25 = 1.789 -> 2.
  CHECK_EQUAL(2, sim::contact_substeps(1e-3, 1e5, 0.0, 0.5));
  // zeta = 0.5 keeps |lambda| = w0, but the dashpot asks L c / (0.05 m) = 8.94 -> 9.
  DOUBLES_EQUAL(447.2136, sim::spring_damper_rate(1e5, 2 * 0.5 * std::sqrt(1e5 * 0.5), 0.5), 1e-3);
  CHECK_EQUAL(9, sim::contact_substeps(1e-3, 1e5, 2 * 0.5 * std::sqrt(1e5 * 0.5), 0.5));
  // zeta = 3: |lambda| = w0 (3 + sqrt 8) = 2606 rad/s -> 11, the dashpot 53.7 -> 54.
  DOUBLES_EQUAL(447.2136 * (3 + std::sqrt(8.0)), sim::spring_damper_rate(1e5, 6 * std::sqrt(1e5 * 0.5), 0.5), 1e-2);
  CHECK_EQUAL(54, sim::contact_substeps(1e-3, 1e5, 6 * std::sqrt(1e5 * 0.5), 0.5));
  // 10 g at 1e5 N/m: w0 = 3162 rad/s -> 13; the friction spring counts where mu > 0.
  sim::ContactModel<double> c = table(1e4, 0.0, 0.01);
  c.tangential_stiffness = 1e5;
  CHECK_EQUAL(4, sim::required_substeps(c, 1e-3));
  c.friction_coefficient = 0.5;
  CHECK_EQUAL(13, sim::required_substeps(c, 1e-3));
}

TEST(Contact, ConfigWithTooFewSubstepsIsRefusedAndYieldsNoNumbers) {
  const sim::ContactModel<double> c = table(1e5, 0.0, 0.01);  // needs 13
  CHECK(sim::validate(c, 1e-3, 12) == sim::ContactError::too_few_substeps);
  CHECK(sim::validate(c, 1e-3, 13) == sim::ContactError::ok);
  sim::ContactModel<double> unstated = c;
  unstated.min_apparent_mass = 0.0;
  CHECK(sim::validate(unstated, 1e-3, 100) == sim::ContactError::apparent_mass_not_stated);
  sim::ContactModel<double> bad = c;
  bad.plane.normal = Vec3<double>(0, 0, 2);
  CHECK(sim::validate(bad, 1e-3, 100) == sim::ContactError::invalid_parameter);
  bad = c;
  bad.damping = -1.0;
  CHECK(sim::validate(bad, 1e-3, 100) == sim::ContactError::invalid_parameter);
  sim::ContactModel<double> off = c;
  off.enabled = false;
  CHECK(sim::validate(off, 1e-3, 1) == sim::ContactError::ok);

  PointPlant refused(point_config(0.01, 0.0, c, 12));
  CHECK(refused.contact_error() == sim::ContactError::too_few_substeps);
  refused.reset(Vec3<double>(0, 0, 0.01));
  refused.step(Vec3<double>::Zero());
  CHECK_FALSE(std::isfinite(refused.q()(2)));
}

TEST(Contact, TooFewSubstepsForTheTrueApparentMassBlowUpAndTheRuleFixesIt) {
  // 10 g resting on a 1e5 N/m table, undamped: L w0 = 3.16 at one sub-step,
  // beyond RK4's stability limit 2 sqrt 2. A config that states 2 kg passes
  // the check with one sub-step, and a 1e-9 m disturbance of the rest depth
  // grows (about 2x per period) until the mass leaves; at the rule's 13
  // sub-steps for 10 g it stays a 1e-9 m oscillation.
  const double m = 0.01, g = 9.81, k = 1e5, rest = m * g / k;
  auto worst_departure = [&](int substeps, double stated_mass) {
    sim::ContactModel<double> c = table(k, 0.0, m);
    c.min_apparent_mass = stated_mass;
    PointPlant p(point_config(m, g, c, substeps));
    CHECK(p.contact_error() == sim::ContactError::ok);
    p.reset(Vec3<double>(0, 0, -rest - 1e-9));
    double worst = 0.0;
    for (int i = 0; i < 200; ++i) {
      p.step(Vec3<double>::Zero());
      const double d = std::abs(p.contact().force.depth - rest);
      worst = std::isfinite(d) ? std::max(worst, d) : 1.0;
    }
    return worst;
  };
  sim::ContactModel<double> wrong = table(k, 0.0, m);
  wrong.min_apparent_mass = 2.0;  // a false bound
  CHECK_EQUAL(1, sim::required_substeps(wrong, 1e-3));
  PointPlant probe(point_config(m, g, wrong, 1));
  DOUBLES_EQUAL(m, probe.apparent_mass(probe.q(), Vec3<double>::UnitZ()), 1e-15);  // what it really is
  CHECK(worst_departure(1, 2.0) > 1e-4);
  CHECK_EQUAL(13, sim::required_substeps(table(k, 0.0, m), 1e-3));
  CHECK(worst_departure(13, m) < 2e-9);
  // The bounce at the rule keeps its energy.
  DOUBLES_EQUAL(1.0, measured_restitution(k, 0.0, m, 13), 1.5e-3);
}

// ----- normal force: static depth, restitution, energy, opening and closing ----------------

TEST(Contact, StaticPressOfAPointMassSinksToMgOverK) {
  for (double k : {1e4, 1e5}) {
    const double m = 2.0, g = 9.81;
    PointPlant p(point_config(m, g, table(k, 0.7, m), sim::required_substeps(table(k, 0.7, m), 1e-3)));
    CHECK(p.contact_error() == sim::ContactError::ok);
    p.reset(Vec3<double>::Zero());
    for (int i = 0; i < 1000; ++i) p.step(Vec3<double>::Zero());
    const auto c = p.contact();
    DOUBLES_EQUAL(m * g / k, c.force.depth, 1e-12 * m * g / k);  // d = F / k
    DOUBLES_EQUAL(m * g, c.force.normal_force, 1e-9);
    CHECK(std::abs(p.qd()(2)) < 1e-12);
  }
}

TEST(Contact, RestitutionOfTheClampedSpringDamperMatchesItsClosedForm) {
  // At the rule's sub-steps (1 kg: 1-2 undamped; the dashpot's bound up to 7 at
  // 1e5 N/m, zeta 0.5), from several heights, so that the impact falls at
  // different points of a sub-step. Measured worst: 7.1e-4 undamped, 1.5 % damped.
  for (double k : {1e4, 1e5}) {
    for (double zeta : {0.0, 0.05, 0.2, 0.5}) {
      const double m = 1.0, c = 2 * zeta * std::sqrt(k * m);
      const int n = sim::required_substeps(table(k, zeta, m), 1e-3);
      const double expected = restitution_closed_form(k, c, m);
      for (double z0 : {1e-4, 1.37e-4, 1.71e-4, 2.05e-4, 2.49e-4}) {
        const double measured = measured_restitution(k, zeta, m, n, 0.0, z0);
        DOUBLES_EQUAL(expected, measured, (zeta == 0.0 ? 1.5e-3 : 2e-2) * expected);
      }
    }
  }
  // zeta = 0.2: e = 0.5717, above the unclamped oscillator's exp(-pi zeta / sqrt(1 - zeta^2)) = 0.5266.
  DOUBLES_EQUAL(0.5717, restitution_closed_form(1e4, 2 * 0.2 * 100, 1.0), 1e-4);
}

TEST(Contact, RestitutionConvergesWithSubsteps) {
  const double k = 1e5, zeta = 0.2, m = 1.0;
  const double expected = restitution_closed_form(k, 2 * zeta * std::sqrt(k * m), m);
  const double e2 = std::abs(measured_restitution(k, zeta, m, 2) - expected);
  const double e8 = std::abs(measured_restitution(k, zeta, m, 8) - expected);
  const double e32 = std::abs(measured_restitution(k, zeta, m, 32) - expected);
  CHECK(e8 < e2);
  CHECK(e32 < e8);
  CHECK(e32 < 1.5e-3 * expected);  // measured 9.2e-4: first order in h, from the dashpot's jump
}

TEST(Contact, UndampedBouncesConserveMechanicalPlusElasticEnergy) {
  // Dropped from 5 cm under gravity, k = 1e5 N/m, at the rule's 2 sub-steps:
  // five bounces in 1 s. Measured drift 1.9e-3 of E0 at 2, 3.8e-5 at 8.
  for (int n : {2, 8}) {
  const double m = 1.0;
  PointPlant p(point_config(m, 9.81, table(1e5, 0.0, m), n));
  p.reset(Vec3<double>(0, 0, 0.05));
  const double e0 = total_energy(p);
  double drift = 0.0;
  int onsets = 0;
  bool was = false;
  for (int i = 0; i < 1000; ++i) {
    p.step(Vec3<double>::Zero());
    drift = std::max(drift, std::abs(total_energy(p) - e0));
    const bool now = p.contact().force.touching;
    onsets += now && !was;
    was = now;
  }
  CHECK(onsets >= 4);
  CHECK(drift < (n == 2 ? 3e-3 : 1e-4) * std::abs(e0));
  }
}

TEST(Contact, DampedBouncesOnlyLoseEnergyAndTheContactOpensAndCloses) {
  const double m = 1.0;
  sim::ContactModel<double> c = table(1e4, 0.1, m);
  PointPlant::Config pc = point_config(m, 9.81, c, 1);
  pc.force_sensor.enabled = true;  // no filter, no bias, no noise: it reads the contact force itself
  PointPlant p(pc);
  p.reset(Vec3<double>(0, 0, 0.05));
  double e_prev = total_energy(p);
  int onsets = 0, separated_samples = 0;
  bool was = false;
  for (int i = 0; i < 1500; ++i) {
    p.step(Vec3<double>::Zero());
    const double e = total_energy(p);
    CHECK(e <= e_prev + 1e-12);
    e_prev = e;
    const auto s = p.contact();
    const WrenchMeasurement<double> w = p.measure_wrench();
    if (!s.force.touching) {  // open: exactly nothing
      ++separated_samples;
      CHECK(s.force.normal_force == 0.0);
      CHECK(s.force.on_robot == Vec3<double>::Zero());
      CHECK(w.force == Vec3<double>::Zero());
    } else {
      CHECK(s.force.normal_force >= 0.0);
      DOUBLES_EQUAL(-s.force.normal_force, w.force(2), 1e-12);  // the tool pushes down on the table
    }
    onsets += s.force.touching && !was;
    was = s.force.touching;
  }
  CHECK(onsets >= 3);
  CHECK(separated_samples > 100);
  CHECK(e_prev < 0.5 * (m * 9.81 * 0.05));  // lost most of it
}

TEST(Contact, ThePaperArmFallingOnATableConservesEnergy) {
  // The planar path (flange_frame of a PlanarChain): the arm falls under zero
  // torque, its tip hits a table y = y_tip - 5 cm; k = 1e4 N/m, no damping.
  ArmPlant::Config pc;
  pc.model = paper_3dof_arm<double>();
  const Vec<double, 3> q0(0.3, 0.8, -0.4);
  PlanarKinematics<double, 3> kin;
  forward_kinematics(pc.model, q0, kin);
  pc.contact.enabled = true;
  pc.contact.plane.point = Vec3<double>(0, kin.joint_position[3].y() - 0.05, 0);
  pc.contact.plane.normal = Vec3<double>::UnitY();
  pc.contact.stiffness = 1e4;
  pc.contact.min_apparent_mass = 0.1;
  CHECK(sim::validate(pc.contact, 1e-3, pc.substeps) == sim::ContactError::ok);
  ArmPlant p(pc);
  p.reset(q0);
  const double e0 = p.energy() + p.contact_energy();
  double drift = 0.0, deepest = 0.0, scale = 0.0;
  for (int i = 0; i < 1000; ++i) {
    p.step(Vec<double, 3>::Zero());
    drift = std::max(drift, std::abs(p.energy() + p.contact_energy() - e0));
    deepest = std::max(deepest, p.contact().force.depth);
    scale = std::max(scale, kinetic_energy(p));
  }
  CHECK(deepest > 1e-3);  // it did hit
  CHECK(scale > 1.0);
  CHECK(drift < 1e-4 * scale);
}

TEST(Contact, ThePandaWithAToolHittingATableConservesEnergy) {
  // The spatial path with a tool offset (J_c = J_v - [R r]x J_w), zero torque, no damping.
  PandaPlant::Config pc;
  pc.model = models::panda<double>();
  const Vec<double, 7> q0 = (Vec<double, 7>() << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4).finished();
  pc.contact.enabled = true;
  pc.contact.tool_offset = Vec3<double>(0.05, 0.02, 0.1);
  pc.contact.stiffness = 1e4;
  pc.contact.min_apparent_mass = 0.2;
  pc.substeps = 4;
  PandaPlant probe(pc);
  const double z_tool = probe.contact_state(q0, Vec<double, 7>::Zero()).point.position.z();
  pc.contact.plane.point = Vec3<double>(0, 0, z_tool - 0.02);
  PandaPlant p(pc);
  CHECK(p.contact_error() == sim::ContactError::ok);
  p.reset(q0);
  const double e0 = p.energy() + p.contact_energy();
  double drift = 0.0, deepest = 0.0, scale = 0.0;
  for (int i = 0; i < 400; ++i) {
    p.step(Vec<double, 7>::Zero());
    drift = std::max(drift, std::abs(p.energy() + p.contact_energy() - e0));
    deepest = std::max(deepest, p.contact().force.depth);
    scale = std::max(scale, kinetic_energy(p));
  }
  CHECK(deepest > 1e-3);
  CHECK(scale > 1.0);
  CHECK(drift < 1e-4 * scale);
}

// ----- friction ----------------------------------------------------------------------------

namespace {
PointPlant::Config friction_config(double mu) {
  sim::ContactModel<double> c = table(1e4, 1.0, 1.0);
  c.friction_coefficient = mu;
  c.tangential_stiffness = 1e4;
  c.tangential_damping = 2.0 * std::sqrt(1e4 * 1.0);  // critically damped on 1 kg
  return point_config(1.0, 9.81, c, sim::required_substeps(c, 1e-3));  // 4: the dashpots
}
}  // namespace

TEST(Contact, APushBelowMuFnSticksAtTheSpringsDeflection) {
  const double mu = 0.5, fn = 9.81, push = 0.8 * mu * fn;
  PointPlant p(friction_config(mu));
  p.reset(Vec3<double>(0.1, 0.2, -fn / 1e4));  // resting on the table
  const Vec3<double> anchor = p.contact_anchor();
  double farthest = 0.0;
  for (int i = 0; i < 1000; ++i) {
    p.step(Vec3<double>(push, 0, 0));
    farthest = std::max(farthest, std::abs(p.q()(0) - 0.1));
    CHECK_FALSE(p.contact().force.sliding);
  }
  CHECK(p.contact_anchor() == anchor);  // it never slipped
  DOUBLES_EQUAL(push / 1e4, p.q()(0) - 0.1, 1e-9);  // at rest the spring holds the push: s = F / k_t
  CHECK(farthest <= push / 1e4 * 1.001);          // critically damped: no overshoot beyond it
  CHECK(std::abs(p.qd()(0)) < 1e-9);
  DOUBLES_EQUAL(-push, p.contact().force.tangential(0), 1e-6);
}

TEST(Contact, APushAboveMuFnSlidesWithMuFnOppositeTheVelocity) {
  const double mu = 0.5, fn = 9.81;
  const Vec3<double> push(1.2 * mu * fn, 0.9 * mu * fn, 0);  // 1.5 mu F_n along (0.8, 0.6)
  PointPlant p(friction_config(mu));
  p.reset(Vec3<double>(0, 0, -fn / 1e4));
  Vec3<double> v1 = Vec3<double>::Zero();
  for (int i = 0; i < 500; ++i) {
    p.step(push);
    if (i < 100) continue;  // past the breakaway
    const auto c = p.contact();
    CHECK(c.force.sliding);
    const Vec3<double> v(p.qd()(0), p.qd()(1), 0);
    DOUBLES_EQUAL(mu * c.force.normal_force, c.force.tangential.norm(), 1e-9);
    CHECK((c.force.tangential.normalized() + v.normalized()).norm() < 1e-9);  // opposite the velocity
    if (i == 199) v1 = v;
    if (i == 499) {  // a = (F - mu F_n) / m along the push, over 0.3 s
      const Vec3<double> a = (v - v1) / 0.3;
      const Vec3<double> expected = push - mu * fn * push.normalized();
      CHECK((a - expected).norm() < 1e-6 * expected.norm());
    }
  }
}

// ----- the Panda pressing on a table, and the sensor's frame -------------------------------

TEST(Contact, ThePandaHeldByGravityPlusJTransposeFdRestsAtFdWithDepthFdOverK) {
  // u = g(q) + J_c^T F_d (Gauss eq. 34 at rest: u = G + J^T F_C), F_d = 10 N
  // down on a table with friction, from touching at rest; joint damping
  // settles it. At rest F_C = F_d (J_c has full row rank), so the depth is
  // F_d / k; the sensor (10 cm tool, offset sideways, 100 Hz filter) reads
  // R_F^T F_d and its moment about the flange.
  PandaPlant::Config pc;
  pc.model = models::panda<double>();
  const Vec<double, 7> q0 = (Vec<double, 7>() << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4).finished();
  pc.friction.viscous.setConstant(2.0);
  pc.contact.enabled = true;
  pc.contact.tool_offset = Vec3<double>(0.05, 0.0, 0.1);
  pc.contact.stiffness = 2e4;
  pc.contact.damping = 60.0;
  pc.contact.friction_coefficient = 0.8;
  pc.contact.tangential_stiffness = 2e4;
  pc.contact.tangential_damping = 60.0;
  pc.contact.min_apparent_mass = 0.5;
  pc.force_sensor.enabled = true;
  pc.force_sensor.filter_cutoff = 100.0;
  pc.substeps = sim::required_substeps(pc.contact, pc.period);  // 3: the dashpot on 0.5 kg
  CHECK_EQUAL(3, pc.substeps);
  PandaPlant probe(pc);
  pc.contact.plane.point = probe.contact_state(q0, Vec<double, 7>::Zero()).point.position;
  PandaPlant p(pc);
  CHECK(p.contact_error() == sim::ContactError::ok);
  // The bound holds at this posture, along the normal and in the plane.
  CHECK(p.apparent_mass(q0, Vec3<double>::UnitZ()) > pc.contact.min_apparent_mass);
  CHECK(p.apparent_mass(q0, Vec3<double>::UnitX()) > pc.contact.min_apparent_mass);
  CHECK(p.apparent_mass(q0, Vec3<double>::UnitY()) > pc.contact.min_apparent_mass);
  p.reset(q0);
  const Vec3<double> fd(0, 0, -10);
  SpatialKinematics<double, 7> kin;
  for (int i = 0; i < 1500; ++i) {
    forward_kinematics(pc.model, p.q(), kin);
    const auto c = p.contact();
    p.step(gravity_torque(pc.model, kin) + c.point.jacobian.transpose() * fd);
  }
  const auto c = p.contact();
  CHECK(p.qd().norm() < 1e-6);
  DOUBLES_EQUAL(10.0 / 2e4, c.force.depth, 1e-6 * 10.0 / 2e4);
  CHECK((-c.force.on_robot - fd).norm() < 1e-5);  // F_C = F_d
  // The sensor: the wrench in the flange frame, computed here in the world and rotated.
  forward_kinematics(pc.model, p.q(), kin);
  const Mat3<double> r = kin.tool_rotation;
  const Vec3<double> lever = c.point.position - kin.tool_position;  // R_F r, world
  const Vec3<double> force_c = -c.force.on_robot;
  const Vec<double, 6> truth = p.sensor_wrench(p.q(), p.qd());
  CHECK((truth.head<3>() - r.transpose() * force_c).norm() < 1e-12);
  CHECK((truth.tail<3>() - r.transpose() * lever.cross(force_c)).norm() < 1e-12);
  // The reading: the same through the 100 Hz filter, settled (the residual
  // motion's lag, 1.6 ms times the force's drift, is what is left).
  const WrenchMeasurement<double> w = p.measure_wrench();
  CHECK(w.valid);
  CHECK((w.force - truth.head<3>()).norm() < 1e-4);
  CHECK((w.moment - truth.tail<3>()).norm() < 1e-5);
  // At the ready pose the flange's z points down: the tool pushes along its own +z.
  CHECK(w.force(2) > 9.99);
  CHECK(w.moment.norm() > 0.4);  // 5 cm x 10 N
}

// ----- the sensor --------------------------------------------------------------------------

TEST(Contact, SensorBiasAndNoiseHaveTheConfiguredStatistics) {
  sim::ForceSensorModel<double> m;
  m.enabled = true;
  m.bias << 1.0, -2.0, 3.0, 0.1, -0.2, 0.3;
  m.noise_std << 0.5, 0.5, 1.0, 0.02, 0.02, 0.05;
  sim::ForceTorqueSensing<double> s(m, 1e-4);
  s.reset(Vec<double, 6>::Zero());
  const int n = 20000;
  Vec<double, 6> sum = Vec<double, 6>::Zero(), sum2 = Vec<double, 6>::Zero();
  for (int i = 0; i < n; ++i) {
    const WrenchMeasurement<double> w = s.measure();
    Vec<double, 6> x;
    x.head<3>() = w.force;
    x.tail<3>() = w.moment;
    sum += x;
    sum2 += x.cwiseProduct(x);
  }
  for (int i = 0; i < 6; ++i) {
    const double mean = sum(i) / n, std = std::sqrt(sum2(i) / n - mean * mean);
    DOUBLES_EQUAL(m.bias(i), mean, 4 * m.noise_std(i) / std::sqrt(double(n)));    // 4 standard errors
    DOUBLES_EQUAL(m.noise_std(i), std, 4 * m.noise_std(i) / std::sqrt(2.0 * n));  // of the sample std too
  }
  // Reproducible: the same seed gives the same first reading after reset.
  s.reset(Vec<double, 6>::Zero());
  const WrenchMeasurement<double> a = s.measure();
  sim::ForceTorqueSensing<double> twin(m, 1e-4);
  twin.reset(Vec<double, 6>::Zero());
  CHECK(a.force == twin.measure().force);
}

TEST(Contact, SensorFilterStepResponseIsOneMinusExp) {
  sim::ForceSensorModel<double> m;
  m.enabled = true;
  m.filter_cutoff = 50.0;
  const double h = 1e-4;
  sim::ForceTorqueSensing<double> s(m, h);
  s.reset(Vec<double, 6>::Zero());
  const Vec<double, 6> step = (Vec<double, 6>() << 1, 2, -3, 0.1, 0.2, -0.3).finished();
  for (int k = 1; k <= 200; ++k) {
    s.update(step);
    const double expected = 1.0 - std::exp(-2 * kPi * 50.0 * k * h);  // 1 - exp(-2 pi f_c t)
    CHECK((s.measure().force - expected * step.head<3>()).norm() < 1e-12);
    CHECK((s.measure().moment - expected * step.tail<3>()).norm() < 1e-12);
  }
  // The time constant: 63.2 % at t = 1 / (2 pi f_c) = 3.18 ms.
  sim::ForceSensorModel<double> off;
  CHECK_FALSE(sim::ForceTorqueSensing<double>(off, h).measure().valid);
}

TEST(Contact, TheInProcessBusDeliversTheWrenchWithTheJointSample) {
  PointPlant::Config pc = point_config(1.0, 9.81, table(1e4, 0.7, 1.0), 3);
  pc.force_sensor.enabled = true;
  pc.force_sensor.bias << 0.5, 0, 0, 0, 0, 0;
  pc.force_sensor.noise_std.setConstant(0.1);
  PointPlant plant(pc), twin(pc);
  plant.reset(Vec3<double>::Zero());
  twin.reset(Vec3<double>::Zero());
  sim::InProcessBus<double, 3, PointPlant> bus(plant);
  hal::JointSample<double, 3> sample;
  for (int i = 0; i < 50; ++i) {
    CHECK(bus.read(sample) == hal::BusResult::ok);
    if (i > 0) twin.step(bus.pending_torque());
    const WrenchMeasurement<double> w = twin.measure_wrench();
    CHECK(sample.wrench.valid);
    CHECK(sample.wrench.force == w.force);  // the plant's sensor, bit for bit
    CHECK(sample.wrench.moment == w.moment);
    bus.write(Vec3<double>::Zero());
  }
  bus.drop_samples(true);
  CHECK(bus.read(sample) == hal::BusResult::timeout);
  CHECK_FALSE(sample.wrench.valid);
  // Without a sensor the sample's wrench stays invalid.
  PointPlant::Config bare = pc;
  bare.force_sensor.enabled = false;
  PointPlant bare_plant(bare);
  bare_plant.reset(Vec3<double>::Zero());
  sim::InProcessBus<double, 3, PointPlant> bare_bus(bare_plant);
  hal::JointSample<double, 3> bare_sample;
  CHECK(bare_bus.read(bare_sample) == hal::BusResult::ok);
  CHECK_FALSE(bare_sample.wrench.valid);
}

TEST(Contact, OffByDefaultThePlantIsBitIdentical) {
  // A contact configured but disabled, and a sensor: the same trajectory, bit for bit,
  // as the plain plant (the default of every existing run).
  ArmPlant::Config plain;
  plain.model = paper_3dof_arm<double>();
  ArmPlant::Config off = plain;
  off.contact = sim::ContactModel<double>{};
  off.contact.stiffness = 1e5;  // ignored while disabled
  off.contact.plane.point = Vec3<double>(0, 10, 0);
  ArmPlant a(plain), b(off);
  a.reset(Vec<double, 3>(0.3, 0.8, -0.4), Vec<double, 3>(0.5, -1.0, 2.0));
  b.reset(Vec<double, 3>(0.3, 0.8, -0.4), Vec<double, 3>(0.5, -1.0, 2.0));
  for (int i = 0; i < 200; ++i) {
    a.step(Vec<double, 3>(1, 0.5, -0.2));
    b.step(Vec<double, 3>(1, 0.5, -0.2));
  }
  CHECK(a.q() == b.q());
  CHECK(a.qd() == b.qd());
  CHECK_FALSE(b.measure_wrench().valid);
  CHECK(b.contact().force.on_robot == Vec3<double>::Zero());
}
