// Plant model standing in for the drives and the arm, for any robot model of
// core/ (planar or spatial chain): integrates the true rigid-body dynamics
// (OSFTDE paper eq. 1)
//   A(q) q-ddot + b(q, q-dot) + g(q) + f(q-dot) = Gamma
// with RK4 at a sub-step of the control period, torque held constant over the
// period (zero-order hold). Optional viscous and Coulomb friction, optional
// sensor effects (drive_sensing.hpp: encoder quantisation, velocity from
// differentiated positions, a drive's velocity filter, position noise). The
// controller only ever sees measure().
//
// Optional contact of the tool point with a plane (contact.hpp; off by
// default, and then every result is bit for bit the plant without it),
// entering the dynamics as in the Gauss-principle paper's eq. (34),
//   u = M q-ddot + C + G + J^T F_C,   i.e.   A q-ddot + b + g + f = Gamma + J_c^T F_env,
// F_env = -F_C the surface's force on the tool, J_c the contact point's 3 x N
// Jacobian; and an optional six-axis force/torque sensor at the flange
// (force_sensing.hpp), read with measure_wrench().
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "osftde/controller_common.hpp"
#include "osftde/sim/contact.hpp"
#include "osftde/sim/drive_sensing.hpp"
#include "osftde/sim/force_sensing.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/spatial_chain.hpp"

namespace osftde::sim {

// Stick-slip friction (off while every breakaway torque is zero): Karnopp's
// model (D. Karnopp, "Computer simulation of stick-slip friction in
// mechanical dynamic systems", ASME J. Dyn. Syst. Meas. Control 107(1), 1985)
// with the Stribeck curve in slip (B. Armstrong-Helouvry, P. Dupont,
// C. Canudas de Wit, "A survey of models, analysis tools and compensation
// methods for the control of machines with friction", Automatica 30(7), 1994):
//   slip, |q-dot_j| >= v_stick:  f_j = (F_c + (F_s - F_c) exp(-(q-dot_j / v_s)^2)) sgn(q-dot_j)
//   stick, |q-dot_j| <  v_stick: f_j = the torque that holds the joint, while |f_j| <= F_s;
//                               beyond F_s the joint breaks away with f_j = F_s sgn(f_j)
// (viscous friction: FrictionModel::viscous, beside it). The arm's joints are
// coupled, so "holds" is solved for the stuck set S together: q-ddot_S set,
// A q-ddot = Gamma - b - g - f with the free joints' f known. Our one
// addition to Karnopp's: a stuck joint's residual velocity (below v_stick) is
// brought to zero with time constant T_stick (q-ddot_S = -q-dot_S / T_stick)
// instead of being kept, so the joint does not creep.
template <typename Scalar, int N>
struct StickSlipFriction {
  Vec<Scalar, N> breakaway = Vec<Scalar, N>::Zero();  // F_s [N m]; all zero = off
  Vec<Scalar, N> coulomb = Vec<Scalar, N>::Zero();    // F_c [N m], the sliding level (<= F_s)
  Scalar stribeck_velocity = Scalar(0.02);            // v_s [rad/s]
  Scalar stick_velocity = Scalar(1e-3);               // v_stick [rad/s], Karnopp's band
  Scalar stick_time_constant = Scalar(1e-3);          // T_stick [s]

  bool enabled() const { return (breakaway.array() > Scalar(0)).any(); }
  // The slip branch (|q-dot_j| >= v_stick) of joint j.
  Scalar slip_torque(int j, Scalar qd) const {
    const Scalar r = qd / stribeck_velocity;
    const Scalar level = coulomb(j) + (breakaway(j) - coulomb(j)) * std::exp(-r * r);
    return qd > Scalar(0) ? level : -level;
  }
};

template <typename Scalar, int N>
struct FrictionModel {
  Vec<Scalar, N> viscous = Vec<Scalar, N>::Zero();  // [N m s/rad]
  Vec<Scalar, N> coulomb = Vec<Scalar, N>::Zero();  // [N m]
  // Coulomb friction is smoothed as coulomb * tanh(qd / coulomb_velocity) so the
  // RK4 sub-steps see a continuous right-hand side.
  Scalar coulomb_velocity = Scalar(1e-3);            // [rad/s]
  StickSlipFriction<Scalar, N> stick_slip{};         // off by default

  // The smooth part (viscous and smoothed Coulomb); the stick-slip part is the plant's (forward_dynamics).
  Vec<Scalar, N> torque(const Vec<Scalar, N>& qd) const {
    Vec<Scalar, N> f;
    for (int i = 0; i < N; ++i) f(i) = viscous(i) * qd(i) + coulomb(i) * std::tanh(qd(i) / coulomb_velocity);
    return f;
  }
};

template <typename Model>
class RigidBodyPlant {
 public:
  using Scalar = typename Model::ScalarType;
  static constexpr int N = Model::dof;
  using Kinematics = typename model_traits<Model>::Kinematics;

  struct Config {
    Model model;                   // the true arm
    Scalar period = Scalar(1e-3);  // control period [s]
    int substeps = 10;             // RK4 steps per control period
    FrictionModel<Scalar, N> friction{};
    SensorModel<Scalar, N> sensor{};
    ContactModel<Scalar> contact{};            // off by default
    ForceSensorModel<Scalar> force_sensor{};   // off by default
  };

  explicit RigidBodyPlant(const Config& c)
      : config_(c),
        sensing_(c.sensor, c.period),
        contact_error_(validate(c.contact, c.period, c.substeps)),
        force_sensing_(c.force_sensor, c.period / Scalar(c.substeps)) {}

  void reset(const Vec<Scalar, N>& q0, const Vec<Scalar, N>& qd0 = Vec<Scalar, N>::Zero()) {
    q_ = q0;
    qd_ = qd0;
    t_ = Scalar(0);
    sensing_.reset(q0);
    if (config_.contact.enabled) {
      anchor_ = contact_state(q_, qd_).point.position;  // touching down here, the spring relaxed
      force_sensing_.reset(sensor_wrench(q_, qd_));
    }
  }

  const Vec<Scalar, N>& q() const { return q_; }
  const Vec<Scalar, N>& qd() const { return qd_; }
  Scalar time() const { return t_; }
  const Config& config() const { return config_; }

  // q-ddot = A(q)^-1 (Gamma - b - g - f), with a contact + J_c^T F_env.
  Vec<Scalar, N> forward_dynamics(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd, const Vec<Scalar, N>& tau) const {
    return config_.contact.enabled ? contact_dynamics(q, qd, tau) : free_dynamics(q, qd, tau);
  }

  // Advance one control period with torque tau held constant.
  void step(const Vec<Scalar, N>& tau);

  // What the drives report at the current instant.
  JointMeasurement<Scalar, N> measure() { return sensing_.measure(q_, qd_); }

  // What the flange's force/torque sensor reports at the current instant
  // (invalid when the config has none). Out of line: the in-process bus calls
  // it every cycle, and inlined it would change the code around the loop.
  WrenchMeasurement<Scalar> measure_wrench();

  // Whether the contact can be integrated as configured (contact.hpp
  // validate(): the sub-step rule). Not ok: step() refuses, the state becomes
  // NaN (every controller then faults on its measurement), so that a run at
  // too few sub-steps cannot pass for a result.
  ContactError contact_error() const { return contact_error_; }

  // The contact at a state: the contact point, its Jacobian, the force.
  struct ContactState {
    ContactPoint<Scalar, N> point;
    ContactForce<Scalar> force;
  };
  ContactState contact_state(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd) const {
    Kinematics kin;
    forward_kinematics(config_.model, q, kin);
    return contact_state(kin, qd);
  }
  // The same from the kinematics at q (a caller that has them already).
  ContactState contact_state(const Kinematics& kin, const Vec<Scalar, N>& qd) const {
    ContactState c;
    c.point = contact_point(flange_frame(config_.model, kin), config_.contact.tool_offset);
    if (!config_.contact.enabled) return c;  // no surface: no force
    const Vec3<Scalar> v = c.point.jacobian * qd;
    c.force = contact_force(config_.contact, c.point.position, v, anchor_);
    return c;
  }
  // Now (the anchor as it stands).
  ContactState contact() const { return contact_state(q_, qd_); }
  // The friction spring's anchor on the plane (contact.hpp).
  const Vec3<Scalar>& contact_anchor() const { return anchor_; }
  // Elastic energy stored in the contact now (add it to energy() for the total).
  Scalar contact_energy() const {
    if (!config_.contact.enabled) return Scalar(0);
    return contact_elastic_energy(config_.contact, contact().point.position, anchor_);
  }
  // The true wrench the sensor sees (force_sensing.hpp): (R_F^T F_C, r x R_F^T F_C).
  Vec<Scalar, 6> sensor_wrench(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd) const;
  // The tool point's apparent mass along a unit world direction u at q,
  // 1 / (u^T J_c A^-1 J_c^T u) (the sub-step rule's m_e).
  Scalar apparent_mass(const Vec<Scalar, N>& q, const Vec3<Scalar>& u) const;

  Scalar energy() const {
    Kinematics kin;
    forward_kinematics(config_.model, q_, kin);
    return mechanical_energy(config_.model, kin, qd_);
  }

 private:
  Vec<Scalar, N> stick_slip_dynamics(const Mat<Scalar, N, N>& a, const Vec<Scalar, N>& rhs, const Vec<Scalar, N>& qd) const;
  // One RK4 sub-step of length h, the torque held: q-ddot = dynamics(q, q-dot).
  template <typename Dynamics>
  void rk4_substep(Scalar h, const Dynamics& dynamics);
  // Without contact, the dynamics as before the contact existed; the
  // contact's dynamics and step are functions of their own, not inlined into
  // it (GCC contracts a * b + c into fused multiply-adds across inlined code:
  // with the contact off the main job's outputs stay the same to the bit,
  // README "Contact").
  Vec<Scalar, N> free_dynamics(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd, const Vec<Scalar, N>& tau) const;
  [[gnu::noinline]] Vec<Scalar, N> contact_dynamics(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd,
                                                    const Vec<Scalar, N>& tau) const;
  [[gnu::noinline]] void contact_step(const Vec<Scalar, N>& tau);

  Config config_;
  Vec<Scalar, N> q_ = Vec<Scalar, N>::Zero();
  Vec<Scalar, N> qd_ = Vec<Scalar, N>::Zero();
  Scalar t_ = Scalar(0);
  DriveSensing<Scalar, N> sensing_;
  ContactError contact_error_;
  Vec3<Scalar> anchor_ = Vec3<Scalar>::Zero();  // the friction spring's anchor, held over a sub-step
  ForceTorqueSensing<Scalar> force_sensing_;
};

template <typename Model>
auto RigidBodyPlant<Model>::free_dynamics(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd,
                                          const Vec<Scalar, N>& tau) const -> Vec<Scalar, N> {
  Kinematics kin;
  forward_kinematics(config_.model, q, kin);
  const Mat<Scalar, N, N> a = mass_matrix(config_.model, kin);
  const Vec<Scalar, N> rhs = tau - nonlinear_effects(config_.model, kin, qd) - config_.friction.torque(qd);
  if (!config_.friction.stick_slip.enabled()) return a.llt().solve(rhs);
  return stick_slip_dynamics(a, rhs, qd);
}

// A q-ddot = Gamma - b - g - f + J_c^T F_env, F_env = -F_C (Gauss eq. 34), the anchor held.
template <typename Model>
auto RigidBodyPlant<Model>::contact_dynamics(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd,
                                             const Vec<Scalar, N>& tau) const -> Vec<Scalar, N> {
  Kinematics kin;
  forward_kinematics(config_.model, q, kin);
  const Mat<Scalar, N, N> a = mass_matrix(config_.model, kin);
  const ContactState c = contact_state(kin, qd);
  const Vec<Scalar, N> rhs = tau - nonlinear_effects(config_.model, kin, qd) - config_.friction.torque(qd) +
                             c.point.jacobian.transpose() * c.force.on_robot;
  if (!config_.friction.stick_slip.enabled()) return a.llt().solve(rhs);
  return stick_slip_dynamics(a, rhs, qd);
}

template <typename Model>
auto RigidBodyPlant<Model>::measure_wrench() -> WrenchMeasurement<Scalar> {
  return force_sensing_.measure();
}

template <typename Model>
auto RigidBodyPlant<Model>::sensor_wrench(const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd) const -> Vec<Scalar, 6> {
  if (!config_.contact.enabled) return Vec<Scalar, 6>::Zero();
  Kinematics kin;
  forward_kinematics(config_.model, q, kin);
  const FlangeFrame<Scalar, N> flange = flange_frame(config_.model, kin);
  const ContactPoint<Scalar, N> point = contact_point(flange, config_.contact.tool_offset);
  const ContactForce<Scalar> f = contact_force(config_.contact, point.position, Vec3<Scalar>(point.jacobian * qd), anchor_);
  Vec<Scalar, 6> w;
  const Vec3<Scalar> force = -(flange.rotation.transpose() * f.on_robot);  // f_s = R_F^T F_C, F_C = -F_env
  w.template head<3>() = force;                                           // (fixed-size blocks: GCC 12's
  w.template tail<3>() = config_.contact.tool_offset.cross(force);         //  -Warray-bounds on a comma init) m_s = r x f_s
  return w;
}

template <typename Model>
auto RigidBodyPlant<Model>::apparent_mass(const Vec<Scalar, N>& q, const Vec3<Scalar>& u) const -> Scalar {
  Kinematics kin;
  forward_kinematics(config_.model, q, kin);
  const Mat<Scalar, 3, N> j = contact_point(flange_frame(config_.model, kin), config_.contact.tool_offset).jacobian;
  const Mat<Scalar, N, N> a = mass_matrix(config_.model, kin);
  const Vec<Scalar, N> jt_u = j.transpose() * u;
  return Scalar(1) / jt_u.dot(a.llt().solve(jt_u));  // 1 / (u^T J_c A^-1 J_c^T u)
}

// Karnopp's stick-slip (StickSlipFriction): the stuck set S solved together,
// through the SPD system diag(A_FF, I) x = (rhs_F - f_F - A_FS qdd_S, qdd_S),
// then f_S = rhs_S - (A x)_S; a stuck joint whose |f_j| exceeds F_s breaks
// away (f_j = F_s sgn f_j) and the set is solved again.
template <typename Model>
auto RigidBodyPlant<Model>::stick_slip_dynamics(const Mat<Scalar, N, N>& a, const Vec<Scalar, N>& rhs,
                                                const Vec<Scalar, N>& qd) const -> Vec<Scalar, N> {
  const StickSlipFriction<Scalar, N>& ss = config_.friction.stick_slip;
  bool stuck[N];
  Vec<Scalar, N> f = Vec<Scalar, N>::Zero();
  for (int j = 0; j < N; ++j) {
    stuck[j] = ss.breakaway(j) > Scalar(0) && std::abs(qd(j)) < ss.stick_velocity;
    if (!stuck[j] && ss.breakaway(j) > Scalar(0)) f(j) = ss.slip_torque(j, qd(j));
  }
  for (int pass = 0; pass <= N; ++pass) {
    Vec<Scalar, N> stuck_acceleration = Vec<Scalar, N>::Zero();  // q-ddot_S, zero on F
    for (int j = 0; j < N; ++j)
      if (stuck[j]) stuck_acceleration(j) = -qd(j) / ss.stick_time_constant;
    Mat<Scalar, N, N> reduced = a;
    Vec<Scalar, N> reduced_rhs = rhs - f - a * stuck_acceleration;
    for (int j = 0; j < N; ++j) {
      if (!stuck[j]) continue;
      reduced.row(j).setZero();
      reduced.col(j).setZero();
      reduced(j, j) = Scalar(1);
      reduced_rhs(j) = stuck_acceleration(j);
    }
    const Vec<Scalar, N> qdd = reduced.llt().solve(reduced_rhs);
    const Vec<Scalar, N> holding = rhs - a * qdd;  // f_S on the stuck rows
    bool broke = false;
    for (int j = 0; j < N; ++j) {
      if (stuck[j] && std::abs(holding(j)) > ss.breakaway(j)) {
        stuck[j] = false;
        f(j) = holding(j) > Scalar(0) ? ss.breakaway(j) : -ss.breakaway(j);
        broke = true;
      }
    }
    if (!broke) return qdd;
  }
  return a.llt().solve(rhs - f);  // every joint broke away (not reached: at most N passes break one each)
}

// RK4 with `substeps` steps per period, the torque held (zero-order hold).
template <typename Model>
void RigidBodyPlant<Model>::step(const Vec<Scalar, N>& tau) {
  if (config_.contact.enabled) {
    contact_step(tau);
    return;
  }
  const Scalar h = config_.period / Scalar(config_.substeps);
  const auto dynamics = [&](const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd) { return free_dynamics(q, qd, tau); };
  for (int s = 0; s < config_.substeps; ++s) rk4_substep(h, dynamics);
  t_ += config_.period;
}

template <typename Model>
template <typename Dynamics>
void RigidBodyPlant<Model>::rk4_substep(Scalar h, const Dynamics& dynamics) {
  const Vec<Scalar, N> k1v = dynamics(q_, qd_);
  const Vec<Scalar, N> k1q = qd_;
  const Vec<Scalar, N> k2v = dynamics(q_ + Scalar(0.5) * h * k1q, qd_ + Scalar(0.5) * h * k1v);
  const Vec<Scalar, N> k2q = qd_ + Scalar(0.5) * h * k1v;
  const Vec<Scalar, N> k3v = dynamics(q_ + Scalar(0.5) * h * k2q, qd_ + Scalar(0.5) * h * k2v);
  const Vec<Scalar, N> k3q = qd_ + Scalar(0.5) * h * k2v;
  const Vec<Scalar, N> k4v = dynamics(q_ + h * k3q, qd_ + h * k3v);
  const Vec<Scalar, N> k4q = qd_ + h * k3v;
  q_ += h / Scalar(6) * (k1q + Scalar(2) * k2q + Scalar(2) * k3q + k4q);
  qd_ += h / Scalar(6) * (k1v + Scalar(2) * k2v + Scalar(2) * k3v + k4v);
}

// The same RK4 with the contact's dynamics, and after each sub-step the
// anchor's return mapping and the sensor's filter.
template <typename Model>
void RigidBodyPlant<Model>::contact_step(const Vec<Scalar, N>& tau) {
  if (contact_error_ != ContactError::ok) {  // refused (contact_error()): no numbers from an unfit integration
    q_.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    qd_.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    t_ += config_.period;
    return;
  }
  const Scalar h = config_.period / Scalar(config_.substeps);
  const auto dynamics = [&](const Vec<Scalar, N>& q, const Vec<Scalar, N>& qd) { return contact_dynamics(q, qd, tau); };
  for (int s = 0; s < config_.substeps; ++s) {
    rk4_substep(h, dynamics);
    {  // the sub-step's end
      Kinematics kin;
      forward_kinematics(config_.model, q_, kin);
      const ContactPoint<Scalar, N> point = contact_point(flange_frame(config_.model, kin), config_.contact.tool_offset);
      anchor_ = updated_anchor(config_.contact, point.position, Vec3<Scalar>(point.jacobian * qd_), anchor_);
      if (config_.force_sensor.enabled) force_sensing_.update(sensor_wrench(q_, qd_));
    }
  }
  t_ += config_.period;
}

template <typename Scalar, int N>
using PlanarPlant = RigidBodyPlant<PlanarChain<Scalar, N>>;
template <typename Scalar, int N>
using SpatialPlant = RigidBodyPlant<SpatialChain<Scalar, N>>;

// The plants of both papers' arms, compiled once in sim/src/plant_instances.cpp.
extern template class RigidBodyPlant<PlanarChain<double, 3>>;
extern template class RigidBodyPlant<SpatialChain<double, 7>>;

}  // namespace osftde::sim
