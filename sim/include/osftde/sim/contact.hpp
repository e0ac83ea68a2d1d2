// Contact of the tool point with a plane (a table, a wall), for the plant
// (rigid_body_plant.hpp). The plane is a point on it and its unit normal n,
// pointing out of the surface into free space. The tool point p sits at
// `tool_offset` r in the flange frame: p = p_F + R_F r.
//
// Normal force: linear Kelvin-Voigt (spring k and dashpot c in parallel),
// clamped so that the surface never pulls:
//   d = n . (p_0 - p)              penetration depth (> 0 inside the surface)
//   F_n = max(0, k d + c d-dot)    for d > 0;  F_n = 0 (exactly) for d <= 0
// Chosen over Hunt-Crossley (F_n = k d^n + lambda d^n d-dot; K. H. Hunt,
// F. R. E. Crossley, "Coefficient of restitution interpreted as damping in
// vibroimpact", ASME J. Appl. Mech. 42(2), 1975) because its static depth,
// its stability limit and its coefficient of restitution have closed forms
// that the tests check: at rest d = F_n / k; for the clamped model the
// contact ends where k d + c d-dot = 0, before d = 0 (T. Schwager,
// T. Poeschel, "Coefficient of restitution and linear-dashpot model
// revisited", Granular Matter 9, 2007): with w0^2 = k/m, beta = c/(2m),
// w = sqrt(w0^2 - beta^2),
//   e = exp(-beta t_c) |cos(w t_c) - (beta/w) sin(w t_c)|,  w t_c = pi - atan2(2 beta w, w^2 - beta^2).
// The price is the jump c d-dot of the force at impact, which the dashpot
// makes (Hunt-Crossley starts from zero); the sub-stepping rule below covers it.
//
// Friction along the plane: Coulomb's law with a tangential spring that
// really sticks, the spring-and-slider of the discrete element method
// (P. A. Cundall, O. D. L. Strack, "A discrete numerical model for granular
// assemblies", Geotechnique 29(1), 1979): an anchor a on the plane, the
// tangential displacement s = P (p - a), P = I - n n^T, v_t = P p-dot,
//   F_trial = -k_t s - c_t v_t,   F_t = F_trial                         if |F_trial| <= mu F_n (stick)
//                                F_t = mu F_n F_trial / |F_trial|      else (slip)
// The anchor is a discrete state, held over a sub-step (the right-hand side
// RK4 sees is then continuous) and moved after each sub-step by the return
// mapping of plasticity (J. C. Simo, T. J. R. Hughes, "Computational
// Inelasticity", Springer 1998, radial return): where k_t |s| > mu F_n it is
// dragged to a = p - s mu F_n / (k_t |s|), so the spring carries the Coulomb
// limit; out of contact it follows the point (a = p). Below mu F_n the point
// stays within mu F_n / k_t of where it touched down; sliding in a straight
// line the force is mu F_n opposite the velocity.
//
// Sub-stepping (RK4, h = L / substeps): the contact's normal and tangential
// dynamics are spring-dampers m_e x-ddot + c x-dot + k x = 0 on the tool's
// apparent mass m_e along the direction, whose fastest eigenvalue has
//   |lambda| = w0                              zeta <= 1   (w0 = sqrt(k / m_e), zeta = c / (2 sqrt(k m_e)))
//   |lambda| = w0 (zeta + sqrt(zeta^2 - 1))    zeta > 1
// RK4 is stable for h |lambda| up to 2 sqrt 2 on the imaginary axis (2.785 on
// the negative real one); for accuracy we ask h |lambda| <= 0.25. The dashpot
// adds a second bound: its force jumps by c d-dot at impact, inside a
// sub-step, where RK4 is first order, and the restitution's error is then
// about 0.3 h c / m_e (measured, 1 kg at 1e4 and 1e5 N/m, zeta 0.05-0.5:
// 0.29-0.33 h c / m_e at 1-2 sub-steps); we ask h c / m_e <= 0.05 (about 1.5 %):
//   substeps >= max(ceil(L |lambda| / 0.25), ceil(L c / (0.05 m_e)))
// (tests/sim/test_contact.cpp, group Contact: the restitution and the energy
// through impacts at that rule). m_e is the smallest apparent mass
// the tool presents along n or along the plane over the motion,
// 1 / (u^T J A^-1 J^T u) (RigidBodyPlant::apparent_mass); the config states
// a lower bound of it and validate() refuses a config whose sub-steps are
// fewer than the rule asks for that bound.
//
// Header-only, fixed-size Eigen, no allocation.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "osftde/planar_chain.hpp"
#include "osftde/spatial_chain.hpp"

namespace osftde::sim {

template <typename Scalar>
struct ContactPlane {
  Vec3<Scalar> point = Vec3<Scalar>::Zero();     // p_0, on the surface [m], world
  Vec3<Scalar> normal = Vec3<Scalar>::UnitZ();   // n, unit, out of the surface into free space
};

template <typename Scalar>
struct ContactModel {
  bool enabled = false;                               // off: the plant is as without contact, bit for bit
  ContactPlane<Scalar> plane{};
  Vec3<Scalar> tool_offset = Vec3<Scalar>::Zero();    // r, the contact point in the flange frame [m]
  Scalar stiffness = Scalar(1e4);                     // k [N/m]
  Scalar damping = Scalar(0);                         // c [N s/m]
  Scalar friction_coefficient = Scalar(0);            // mu; 0 = frictionless
  Scalar tangential_stiffness = Scalar(1e4);          // k_t [N/m]
  Scalar tangential_damping = Scalar(0);              // c_t [N s/m]
  Scalar min_apparent_mass = Scalar(0);               // lower bound of m_e [kg] for the sub-step rule; 0: not stated
};

// h |lambda| and h c / m_e the sub-step rule allows (see the head of the file).
inline constexpr double kContactStepTheta = 0.25;
inline constexpr double kContactDashpotTheta = 0.05;

// |lambda| of m x-ddot + c x-dot + k x = 0, the fastest eigenvalue.
template <typename Scalar>
Scalar spring_damper_rate(Scalar k, Scalar c, Scalar m) {
  const Scalar w0 = std::sqrt(k / m);
  const Scalar zeta = c / (Scalar(2) * std::sqrt(k * m));
  return zeta <= Scalar(1) ? w0 : w0 * (zeta + std::sqrt(zeta * zeta - Scalar(1)));
}

// Sub-steps per control period L that keep h |lambda| <= 0.25 and
// h c / m <= 0.05 for stiffness k, damping c and apparent mass m, at least 1.
template <typename Scalar>
int contact_substeps(Scalar period, Scalar k, Scalar c, Scalar m) {
  const double by_rate = std::ceil(static_cast<double>(period * spring_damper_rate(k, c, m)) / kContactStepTheta);
  const double by_dashpot = std::ceil(static_cast<double>(period * c / m) / kContactDashpotTheta);
  return std::max(1, static_cast<int>(std::max(by_rate, by_dashpot)));
}

// The rule for a contact model: normal and, with friction, tangential spring
// on the stated bound of the apparent mass.
template <typename Scalar>
int required_substeps(const ContactModel<Scalar>& m, Scalar period) {
  int n = contact_substeps(period, m.stiffness, m.damping, m.min_apparent_mass);
  if (m.friction_coefficient > Scalar(0))
    n = std::max(n, contact_substeps(period, m.tangential_stiffness, m.tangential_damping, m.min_apparent_mass));
  return n;
}

enum class ContactError : std::uint8_t {
  ok = 0,
  invalid_parameter,      // k or k_t not positive, c, c_t or mu negative, n not unit, a value not finite
  apparent_mass_not_stated,  // min_apparent_mass not positive: the sub-step rule has nothing to go on
  too_few_substeps,       // substeps below required_substeps()
};

inline const char* to_string(ContactError e) {
  switch (e) {
    case ContactError::ok: return "ok";
    case ContactError::invalid_parameter: return "invalid_parameter";
    case ContactError::apparent_mass_not_stated: return "apparent_mass_not_stated";
    case ContactError::too_few_substeps: return "too_few_substeps";
  }
  return "?";
}

// Whether the plant may integrate this contact at `substeps` per period L.
template <typename Scalar>
ContactError validate(const ContactModel<Scalar>& m, Scalar period, int substeps) {
  if (!m.enabled) return ContactError::ok;
  const bool finite = all_finite(m.plane.point) && all_finite(m.plane.normal) && all_finite(m.tool_offset) &&
                      std::isfinite(m.stiffness) && std::isfinite(m.damping) &&
                      std::isfinite(m.friction_coefficient) && std::isfinite(m.tangential_stiffness) &&
                      std::isfinite(m.tangential_damping) && std::isfinite(m.min_apparent_mass);
  if (!finite || !(m.stiffness > Scalar(0)) || m.damping < Scalar(0) || m.friction_coefficient < Scalar(0) ||
      !(m.tangential_stiffness > Scalar(0)) || m.tangential_damping < Scalar(0) ||
      std::abs(m.plane.normal.norm() - Scalar(1)) > Scalar(1e-9) || !(period > Scalar(0)) || substeps < 1)
    return ContactError::invalid_parameter;
  if (!(m.min_apparent_mass > Scalar(0))) return ContactError::apparent_mass_not_stated;
  if (substeps < required_substeps(m, period)) return ContactError::too_few_substeps;
  return ContactError::ok;
}

// The flange frame of a chain in world coordinates and its 6 x N geometric
// Jacobian (rows 0-2 the origin's linear velocity, 3-5 the angular velocity).
template <typename Scalar, int N>
struct FlangeFrame {
  Vec3<Scalar> position = Vec3<Scalar>::Zero();
  Mat3<Scalar> rotation = Mat3<Scalar>::Identity();
  Mat<Scalar, 6, N> jacobian = Mat<Scalar, 6, N>::Zero();
};

// Spatial chain: the tool frame of spatial_chain.hpp (for the Panda, the flange).
template <typename Scalar, int N>
FlangeFrame<Scalar, N> flange_frame(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k) {
  FlangeFrame<Scalar, N> f;
  f.position = k.tool_position;
  f.rotation = k.tool_rotation;
  f.jacobian = tool_jacobian(m, k);
  return f;
}

// Planar chain in the (x, y) plane: the tip at z = 0, rotated about z by the
// last link's absolute angle phi; the pose Jacobian (x, y, phi) of
// planar_chain.hpp gives the linear rows x, y and the angular row z.
template <typename Scalar, int N>
FlangeFrame<Scalar, N> flange_frame(const PlanarChain<Scalar, N>&, const PlanarKinematics<Scalar, N>& k) {
  FlangeFrame<Scalar, N> f;
  const Vec<Scalar, 3> pose = end_effector_pose(k);
  f.position = Vec3<Scalar>(pose(0), pose(1), Scalar(0));
  f.rotation = Eigen::AngleAxis<Scalar>(pose(2), Vec3<Scalar>::UnitZ()).toRotationMatrix();
  const Mat<Scalar, 3, N> j = end_effector_jacobian(k);
  f.jacobian.row(0) = j.row(0);
  f.jacobian.row(1) = j.row(1);
  f.jacobian.row(5) = j.row(2);
  return f;
}

// The contact point p = p_F + R_F r and its 3 x N Jacobian
// J_c = J_v - [R_F r]x J_w (the velocity of a point fixed to the flange).
template <typename Scalar, int N>
struct ContactPoint {
  Vec3<Scalar> position = Vec3<Scalar>::Zero();
  Mat<Scalar, 3, N> jacobian = Mat<Scalar, 3, N>::Zero();
};

template <typename Scalar, int N>
ContactPoint<Scalar, N> contact_point(const FlangeFrame<Scalar, N>& f, const Vec3<Scalar>& tool_offset) {
  ContactPoint<Scalar, N> c;
  const Vec3<Scalar> r = f.rotation * tool_offset;
  c.position = f.position + r;
  c.jacobian = f.jacobian.template topRows<3>();
  for (int i = 0; i < N; ++i)
    c.jacobian.col(i) -= r.cross(Vec3<Scalar>(f.jacobian.template block<3, 1>(3, i)));  // omega x r = -r x omega
  return c;
}

// The contact's force at the point p moving at v, anchor a held.
template <typename Scalar>
struct ContactForce {
  Vec3<Scalar> on_robot = Vec3<Scalar>::Zero();  // what the surface exerts on the tool (= -F_C of Gauss eq. 34)
  Scalar depth = Scalar(0);                       // d [m]; <= 0 separated
  Scalar normal_force = Scalar(0);                // F_n [N], >= 0
  Vec3<Scalar> tangential = Vec3<Scalar>::Zero(); // F_t [N], in the plane (part of on_robot)
  bool touching = false;                          // d > 0
  bool sliding = false;                           // |F_trial| > mu F_n (the Coulomb limit holds F_t)
};

template <typename Scalar>
ContactForce<Scalar> contact_force(const ContactModel<Scalar>& m, const Vec3<Scalar>& p, const Vec3<Scalar>& v,
                                   const Vec3<Scalar>& anchor) {
  ContactForce<Scalar> f;
  const Vec3<Scalar>& n = m.plane.normal;
  f.depth = n.dot(m.plane.point - p);  // d = n . (p_0 - p)
  if (!(f.depth > Scalar(0))) return f;  // separated: exactly zero force
  f.touching = true;
  const Scalar depth_rate = -n.dot(v);  // d-dot
  f.normal_force = std::max(Scalar(0), m.stiffness * f.depth + m.damping * depth_rate);  // F_n = max(0, k d + c d-dot)
  f.on_robot = f.normal_force * n;
  if (m.friction_coefficient > Scalar(0)) {
    const Vec3<Scalar> s = (p - anchor) - n * n.dot(p - anchor);  // s = P (p - a)
    const Vec3<Scalar> vt = v - n * n.dot(v);                      // v_t = P v
    const Vec3<Scalar> trial = -m.tangential_stiffness * s - m.tangential_damping * vt;
    const Scalar limit = m.friction_coefficient * f.normal_force;  // mu F_n
    const Scalar size = trial.norm();
    if (size > limit) {
      f.sliding = true;
      f.tangential = size > Scalar(0) ? Vec3<Scalar>(trial * (limit / size)) : Vec3<Scalar>::Zero();
    } else {
      f.tangential = trial;
    }
    f.on_robot += f.tangential;
  }
  return f;
}

// The anchor after a sub-step ending at p (radial return): out of contact it
// follows the point; in contact it is dragged where the spring alone would
// exceed the Coulomb limit of the normal force at (p, v).
template <typename Scalar>
Vec3<Scalar> updated_anchor(const ContactModel<Scalar>& m, const Vec3<Scalar>& p, const Vec3<Scalar>& v,
                            const Vec3<Scalar>& anchor) {
  const Vec3<Scalar>& n = m.plane.normal;
  const Scalar depth = n.dot(m.plane.point - p);
  if (!(depth > Scalar(0)) || !(m.friction_coefficient > Scalar(0))) return p;
  const Scalar normal_force = std::max(Scalar(0), m.stiffness * depth - m.damping * n.dot(v));
  const Vec3<Scalar> s = (p - anchor) - n * n.dot(p - anchor);
  const Scalar spring = m.tangential_stiffness * s.norm();
  const Scalar limit = m.friction_coefficient * normal_force;
  if (spring <= limit) return anchor;
  return p - s * (limit / spring);  // k_t |s| = mu F_n afterwards
}

// Energy stored in the contact's springs: k d^2 / 2 (d > 0) and, with
// friction, k_t |s|^2 / 2.
template <typename Scalar>
Scalar contact_elastic_energy(const ContactModel<Scalar>& m, const Vec3<Scalar>& p, const Vec3<Scalar>& anchor) {
  const Vec3<Scalar>& n = m.plane.normal;
  const Scalar depth = n.dot(m.plane.point - p);
  if (!(depth > Scalar(0))) return Scalar(0);
  Scalar e = Scalar(0.5) * m.stiffness * depth * depth;
  if (m.friction_coefficient > Scalar(0)) {
    const Vec3<Scalar> s = (p - anchor) - n * n.dot(p - anchor);
    e += Scalar(0.5) * m.tangential_stiffness * s.squaredNorm();
  }
  return e;
}

}  // namespace osftde::sim
