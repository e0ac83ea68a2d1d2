// Planar serial chain of revolute joints in the vertical (x, y) plane.
//
// Conventions (the OSFTDE paper's Fig. 1 arm): joint i rotates link i about the
// z axis at the tip of link i-1; q_i is measured relative to the previous link,
// counter-clockwise, zero along +x for the first link. Gravity acts along -y.
// Link i has length l_i, mass m_i, centre of mass at distance c_i from its
// joint along the link, and rotational inertia I_i about its centre of mass.
//
// Algorithms are free functions over (model, state), Pinocchio style. All sizes
// are compile-time; nothing here allocates or throws.
#pragma once

#include <array>
#include <cmath>

#include "osftde/types.hpp"

namespace osftde {

template <typename Scalar, int N>
struct PlanarChain {
  static_assert(N >= 1, "a chain has at least one link");
  using ScalarType = Scalar;
  static constexpr int dof = N;

  std::array<Scalar, N> length{};          // l_i [m]
  std::array<Scalar, N> mass{};            // m_i [kg]
  std::array<Scalar, N> com{};             // c_i [m], from joint i along link i
  std::array<Scalar, N> inertia{};         // I_i [kg m^2], about the centre of mass
  Scalar gravity = Scalar(9.81);           // [m/s^2], acting along -y
};

// N equal uniform rods: length l, mass m, centre of mass at l/2, inertia m l^2/12.
template <typename Scalar, int N>
constexpr PlanarChain<Scalar, N> uniform_rod_chain(Scalar l, Scalar m, Scalar g = Scalar(9.81)) {
  PlanarChain<Scalar, N> model{};
  for (int i = 0; i < N; ++i) {
    model.length[i] = l;
    model.mass[i] = m;
    model.com[i] = l / Scalar(2);
    model.inertia[i] = m * l * l / Scalar(12);
  }
  model.gravity = g;
  return model;
}

// The OSFTDE paper's robot: 3 links, 0.5 m, 1.0 kg, uniform rods.
template <typename Scalar = double>
constexpr PlanarChain<Scalar, 3> paper_3dof_arm() {
  return uniform_rod_chain<Scalar, 3>(Scalar(0.5), Scalar(1.0));
}

// The same geometry with each link's mass and inertia multiplied by a factor
// (1 + relative_error[i]); the centre of mass stays where it is.
template <typename Scalar, int N>
constexpr PlanarChain<Scalar, N> scale_link_inertia(PlanarChain<Scalar, N> model,
                                                    const std::array<Scalar, N>& relative_error) {
  for (int i = 0; i < N; ++i) {
    model.mass[i] *= Scalar(1) + relative_error[i];
    model.inertia[i] *= Scalar(1) + relative_error[i];
  }
  return model;
}

// Positions of every joint and of the tip, and each link's absolute angle.
template <typename Scalar, int N>
struct PlanarKinematics {
  std::array<Vec2<Scalar>, N + 1> joint_position;  // joint_position[N] is the tip
  std::array<Vec2<Scalar>, N> direction;           // unit vector along link i
  std::array<Scalar, N> absolute_angle;            // theta_i = q_0 + ... + q_i

  PlanarKinematics() {  // defined contents from the start (copies are then well-defined)
    for (auto& p : joint_position) p.setZero();
    for (auto& d : direction) d.setZero();
    absolute_angle.fill(Scalar(0));
  }
};

namespace detail {
// k x r for the planar cross product of the z axis with an in-plane vector.
template <typename Scalar>
inline Vec2<Scalar> perp(const Vec2<Scalar>& r) {
  return Vec2<Scalar>(-r.y(), r.x());
}
// z component of a x b for in-plane vectors.
template <typename Scalar>
inline Scalar cross(const Vec2<Scalar>& a, const Vec2<Scalar>& b) {
  return a.x() * b.y() - a.y() * b.x();
}
}  // namespace detail

template <typename Scalar, int N>
void forward_kinematics(const PlanarChain<Scalar, N>& model, const Vec<Scalar, N>& q,
                        PlanarKinematics<Scalar, N>& kin) {
  using std::cos;
  using std::sin;
  Scalar theta = Scalar(0);
  kin.joint_position[0].setZero();
  for (int i = 0; i < N; ++i) {
    theta += q(i);
    kin.absolute_angle[i] = theta;
    kin.direction[i] = Vec2<Scalar>(cos(theta), sin(theta));
    kin.joint_position[i + 1] = kin.joint_position[i] + model.length[i] * kin.direction[i];
  }
}

// End-effector pose (x, y, phi), phi the absolute angle of the last link.
template <typename Scalar, int N>
Vec<Scalar, 3> end_effector_pose(const PlanarKinematics<Scalar, N>& kin) {
  Vec<Scalar, 3> x;
  x << kin.joint_position[N], kin.absolute_angle[N - 1];
  return x;
}

// Geometric Jacobian of the end-effector pose (x, y, phi): column j is
// (k x (p_tip - p_j), 1).
template <typename Scalar, int N>
Mat<Scalar, 3, N> end_effector_jacobian(const PlanarKinematics<Scalar, N>& kin) {
  Mat<Scalar, 3, N> jac;
  const Vec2<Scalar>& tip = kin.joint_position[N];
  for (int j = 0; j < N; ++j) {
    jac.template block<2, 1>(0, j) = detail::perp<Scalar>(tip - kin.joint_position[j]);
    jac(2, j) = Scalar(1);
  }
  return jac;
}

// J-dot q-dot of the end-effector pose: the tip acceleration at q-ddot = 0,
// -sum_i omega_i^2 l_i e_i (centripetal terms only); the orientation row is 0.
template <typename Scalar, int N>
Vec<Scalar, 3> end_effector_jdot_qdot(const PlanarChain<Scalar, N>& model,
                                      const PlanarKinematics<Scalar, N>& kin,
                                      const Vec<Scalar, N>& qd) {
  Vec2<Scalar> a = Vec2<Scalar>::Zero();
  Scalar omega = Scalar(0);
  for (int i = 0; i < N; ++i) {
    omega += qd(i);
    a -= omega * omega * model.length[i] * kin.direction[i];
  }
  Vec<Scalar, 3> out;
  out << a, Scalar(0);
  return out;
}

// Recursive Newton-Euler inverse dynamics, O(N):
//   tau = A(q) qdd + b(q, qd) + gravity_scale * g(q)   (eq. 1 without friction)
// Forward pass: link angular velocity/acceleration and the linear acceleration
// of each joint and centre of mass (gravity entered as a base acceleration of
// +g along y). Backward pass: force and moment each link receives from its
// parent; the joint torque is that moment about the joint.
template <typename Scalar, int N>
Vec<Scalar, N> inverse_dynamics(const PlanarChain<Scalar, N>& model, const PlanarKinematics<Scalar, N>& kin,
                                const Vec<Scalar, N>& qd, const Vec<Scalar, N>& qdd,
                                Scalar gravity_scale = Scalar(1)) {
  using detail::cross;
  using detail::perp;
  std::array<Scalar, N> alpha;
  std::array<Vec2<Scalar>, N> a_com;
  Vec2<Scalar> a_joint(Scalar(0), gravity_scale * model.gravity);
  Scalar omega = Scalar(0);
  Scalar acc = Scalar(0);
  for (int i = 0; i < N; ++i) {
    omega += qd(i);
    acc += qdd(i);
    alpha[i] = acc;
    const Vec2<Scalar>& e = kin.direction[i];
    const Vec2<Scalar> tangential = acc * perp<Scalar>(e) - omega * omega * e;
    a_com[i] = a_joint + model.com[i] * tangential;
    a_joint += model.length[i] * tangential;
  }
  Vec<Scalar, N> tau;
  Vec2<Scalar> f_child = Vec2<Scalar>::Zero();  // force link i exerts... received by link i+1
  Scalar n_child = Scalar(0);                   // moment about joint i+1
  for (int i = N - 1; i >= 0; --i) {
    const Vec2<Scalar>& e = kin.direction[i];
    const Vec2<Scalar> f_inertial = model.mass[i] * a_com[i];
    const Vec2<Scalar> f = f_inertial + f_child;
    const Scalar n = model.inertia[i] * alpha[i] + cross<Scalar>(model.com[i] * e, f_inertial) +
                     cross<Scalar>(model.length[i] * e, f_child) + n_child;
    tau(i) = n;
    f_child = f;
    n_child = n;
  }
  return tau;
}

// b(q, qd) + g(q) in one RNEA pass (qdd = 0).
template <typename Scalar, int N>
Vec<Scalar, N> nonlinear_effects(const PlanarChain<Scalar, N>& model, const PlanarKinematics<Scalar, N>& kin,
                                 const Vec<Scalar, N>& qd) {
  return inverse_dynamics(model, kin, qd, Vec<Scalar, N>::Zero().eval());
}

// g(q) alone.
template <typename Scalar, int N>
Vec<Scalar, N> gravity_torque(const PlanarChain<Scalar, N>& model, const PlanarKinematics<Scalar, N>& kin) {
  const Vec<Scalar, N> zero = Vec<Scalar, N>::Zero();
  return inverse_dynamics(model, kin, zero, zero);
}

// Composite-rigid-body algorithm for the joint-space inertia A(q), O(N^2).
// Composite body j (links j..N-1) has mass M_j, centre of mass C_j and polar
// inertia I_j about joint j. A unit acceleration of joint j accelerates it
// rigidly about p_j: its force is M_j k x (C_j - p_j) and its moment about p_j
// is I_j, so A(i, j) = I_j + (p_j - p_i) x F_j for i <= j.
template <typename Scalar, int N>
Mat<Scalar, N, N> mass_matrix(const PlanarChain<Scalar, N>& model, const PlanarKinematics<Scalar, N>& kin) {
  using detail::cross;
  using detail::perp;
  Mat<Scalar, N, N> a;
  Scalar composite_mass = Scalar(0);
  Vec2<Scalar> composite_moment = Vec2<Scalar>::Zero();  // sum m c (first moment about origin)
  Scalar composite_inertia_origin = Scalar(0);            // polar inertia about the origin
  for (int j = N - 1; j >= 0; --j) {
    const Vec2<Scalar> c = kin.joint_position[j] + model.com[j] * kin.direction[j];
    composite_mass += model.mass[j];
    composite_moment += model.mass[j] * c;
    composite_inertia_origin += model.inertia[j] + model.mass[j] * c.squaredNorm();
    const Vec2<Scalar>& p = kin.joint_position[j];
    // Parallel-axis shift of the polar inertia from the origin to p_j.
    const Scalar inertia_about_joint =
        composite_inertia_origin - Scalar(2) * p.dot(composite_moment) + composite_mass * p.squaredNorm();
    const Vec2<Scalar> force = perp<Scalar>(composite_moment - composite_mass * p);
    for (int i = 0; i <= j; ++i) {
      a(i, j) = inertia_about_joint + cross<Scalar>(p - kin.joint_position[i], force);
      a(j, i) = a(i, j);
    }
  }
  return a;
}

// Kinetic and potential energy (zero potential at y = 0), for plant checks.
template <typename Scalar, int N>
Scalar mechanical_energy(const PlanarChain<Scalar, N>& model, const PlanarKinematics<Scalar, N>& kin,
                         const Vec<Scalar, N>& qd) {
  using detail::perp;
  Scalar energy = Scalar(0);
  Vec2<Scalar> v_joint = Vec2<Scalar>::Zero();
  Scalar omega = Scalar(0);
  for (int i = 0; i < N; ++i) {
    omega += qd(i);
    const Vec2<Scalar> w = omega * perp<Scalar>(kin.direction[i]);
    const Vec2<Scalar> v_com = v_joint + model.com[i] * w;
    const Scalar y_com = kin.joint_position[i].y() + model.com[i] * kin.direction[i].y();
    energy += Scalar(0.5) * model.mass[i] * v_com.squaredNorm() + Scalar(0.5) * model.inertia[i] * omega * omega +
              model.mass[i] * model.gravity * y_com;
    v_joint += model.length[i] * w;
  }
  return energy;
}

}  // namespace osftde
