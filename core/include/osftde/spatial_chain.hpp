// Spatial serial chain of revolute and prismatic joints, all sizes fixed at
// compile time.
//
// Conventions: joint i sits in the frame of link i-1 at a fixed transform
// (tree_rotation[i], tree_translation[i]); it rotates about, or slides along,
// `axis[i]` (a unit vector in that joint frame); after the joint motion the
// frame is link i's frame, in which its mass, centre of mass and inertia
// (about the centre of mass) are given. `tool_*` place the end-effector frame
// in the last link's frame. Gravity is a world-frame vector.
//
// Algorithms are free functions over (model, kinematics), in world-frame
// Newton-Euler form: forward kinematics, 6-D geometric Jacobian of the tool,
// J-dot q-dot, recursive Newton-Euler (O(N)), composite-rigid-body mass
// matrix (O(N^2)). No heap, no exceptions.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Geometry>

#include "osftde/types.hpp"

namespace osftde {

enum class JointType : unsigned char { revolute, prismatic };

template <typename Scalar>
using Vec3 = Vec<Scalar, 3>;
template <typename Scalar>
using Mat3 = Mat<Scalar, 3, 3>;

template <typename Scalar, int N>
struct SpatialChain {
  static_assert(N >= 1, "a chain has at least one joint");
  using ScalarType = Scalar;
  static constexpr int dof = N;

  std::array<JointType, N> type{};
  std::array<Mat3<Scalar>, N> tree_rotation{};
  std::array<Vec3<Scalar>, N> tree_translation{};
  std::array<Vec3<Scalar>, N> axis{};
  std::array<Scalar, N> mass{};
  std::array<Vec3<Scalar>, N> com{};            // in the link frame
  std::array<Mat3<Scalar>, N> inertia{};        // about the centre of mass, link frame
  Mat3<Scalar> tool_rotation = Mat3<Scalar>::Identity();
  Vec3<Scalar> tool_translation = Vec3<Scalar>::Zero();
  Vec3<Scalar> gravity = Vec3<Scalar>(Scalar(0), Scalar(0), Scalar(-9.81));
};

template <typename Scalar, int N>
struct SpatialKinematics {
  std::array<Mat3<Scalar>, N> rotation;    // R_i of link i in the world
  std::array<Vec3<Scalar>, N> origin;      // o_i, joint i's origin in the world
  std::array<Vec3<Scalar>, N> joint_axis;  // z_i, joint i's axis in the world
  Mat3<Scalar> tool_rotation = Mat3<Scalar>::Identity();
  Vec3<Scalar> tool_position = Vec3<Scalar>::Zero();

  SpatialKinematics() {  // defined contents from the start (copies are then well-defined)
    for (auto& r : rotation) r.setIdentity();
    for (auto& o : origin) o.setZero();
    for (auto& z : joint_axis) z.setZero();
  }
};

namespace detail {
template <typename Scalar>
bool is_unit_z(const Vec3<Scalar>& a) {
  return a(0) == Scalar(0) && a(1) == Scalar(0) && a(2) == Scalar(1);
}
}  // namespace detail

// The path forward kinematics takes at each joint depends on the model's
// constants only. A controller decides it once, when it is built, from its own
// copy of the model (prepare_task_context, spatial_tasks.hpp); the plain
// forward_kinematics(m, q, k) decides it at every call. Both then run the same
// arithmetic.
template <int N>
struct ForwardKinematicsPlan {
  std::array<bool, N> revolute{};  // else prismatic
  std::array<bool, N> along_z{};   // axis[i] = +z of the joint frame
};

template <typename Scalar, int N>
ForwardKinematicsPlan<N> plan_forward_kinematics(const SpatialChain<Scalar, N>& m) {
  ForwardKinematicsPlan<N> plan;
  for (int i = 0; i < N; ++i) {
    plan.revolute[i] = m.type[i] == JointType::revolute;
    plan.along_z[i] = detail::is_unit_z(m.axis[i]);
  }
  return plan;
}

// Forward kinematics. A joint axis along +z of its joint frame (modified DH,
// and most URDFs) takes a fast path: R Rot_z(theta) only mixes R's first two
// columns, and the world axis is R's third column (12 multiplications instead
// of the 45 of the general Rodrigues rotation and its product).
template <typename Scalar, int N>
void forward_kinematics(const SpatialChain<Scalar, N>& m, const ForwardKinematicsPlan<N>& plan,
                        const Vec<Scalar, N>& q, SpatialKinematics<Scalar, N>& k) {
  using std::cos;
  using std::sin;
  Mat3<Scalar> r = Mat3<Scalar>::Identity();
  Vec3<Scalar> p = Vec3<Scalar>::Zero();
  for (int i = 0; i < N; ++i) {
    const Mat3<Scalar> r_joint_frame = r * m.tree_rotation[i];
    Vec3<Scalar> o = p + r * m.tree_translation[i];
    const bool along_z = plan.along_z[i];
    const Vec3<Scalar> z = along_z ? Vec3<Scalar>(r_joint_frame.col(2)) : Vec3<Scalar>(r_joint_frame * m.axis[i]);
    if (plan.revolute[i] && along_z) {
      const Scalar c = cos(q(i)), s = sin(q(i));
      r.col(0) = c * r_joint_frame.col(0) + s * r_joint_frame.col(1);
      r.col(1) = c * r_joint_frame.col(1) - s * r_joint_frame.col(0);
      r.col(2) = r_joint_frame.col(2);
    } else if (plan.revolute[i]) {
      r = r_joint_frame * Eigen::AngleAxis<Scalar>(q(i), m.axis[i]).toRotationMatrix();
    } else {
      r = r_joint_frame;
      o += q(i) * z;
    }
    k.rotation[i] = r;
    k.origin[i] = o;
    k.joint_axis[i] = z;
    p = o;
  }
  k.tool_rotation = r * m.tool_rotation;
  k.tool_position = p + r * m.tool_translation;
}

template <typename Scalar, int N>
void forward_kinematics(const SpatialChain<Scalar, N>& m, const Vec<Scalar, N>& q, SpatialKinematics<Scalar, N>& k) {
  forward_kinematics(m, plan_forward_kinematics(m), q, k);
}

// 6 x N geometric Jacobian of the tool frame: rows 0-2 linear velocity of the
// tool point, rows 3-5 angular velocity, both in world coordinates.
template <typename Scalar, int N>
Mat<Scalar, 6, N> tool_jacobian(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k) {
  Mat<Scalar, 6, N> j;
  for (int i = 0; i < N; ++i) {
    const Vec3<Scalar>& z = k.joint_axis[i];
    if (m.type[i] == JointType::revolute) {
      j.template block<3, 1>(0, i) = z.cross(k.tool_position - k.origin[i]);
      j.template block<3, 1>(3, i) = z;
    } else {
      j.template block<3, 1>(0, i) = z;
      j.template block<3, 1>(3, i).setZero();
    }
  }
  return j;
}

namespace detail {
// Forward Newton-Euler pass shared by RNEA and J-dot q-dot: angular velocity and
// acceleration of each link and linear acceleration of each joint origin.
template <typename Scalar, int N>
void spatial_forward_pass(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k,
                          const Vec<Scalar, N>& qd, const Vec<Scalar, N>& qdd, const Vec3<Scalar>& base_acceleration,
                          std::array<Vec3<Scalar>, N>& omega, std::array<Vec3<Scalar>, N>& alpha,
                          std::array<Vec3<Scalar>, N>& a_origin) {
  Vec3<Scalar> w = Vec3<Scalar>::Zero(), dw = Vec3<Scalar>::Zero(), a = base_acceleration;
  Vec3<Scalar> o_prev = Vec3<Scalar>::Zero();
  for (int i = 0; i < N; ++i) {
    const Vec3<Scalar>& z = k.joint_axis[i];
    const Vec3<Scalar> r = k.origin[i] - o_prev;
    a = a + dw.cross(r) + w.cross(w.cross(r));
    if (m.type[i] == JointType::revolute) {
      dw = dw + z * qdd(i) + w.cross(z * qd(i));
      w = w + z * qd(i);
    } else {
      a = a + z * qdd(i) + Scalar(2) * w.cross(z * qd(i));
    }
    omega[i] = w;
    alpha[i] = dw;
    a_origin[i] = a;
    o_prev = k.origin[i];
  }
}
}  // namespace detail

// J-dot q-dot of the tool frame (the tool's acceleration at q-ddot = 0).
template <typename Scalar, int N>
Vec<Scalar, 6> tool_jdot_qdot(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k,
                              const Vec<Scalar, N>& qd) {
  std::array<Vec3<Scalar>, N> w, dw, a;
  detail::spatial_forward_pass<Scalar, N>(m, k, qd, Vec<Scalar, N>::Zero().eval(), Vec3<Scalar>::Zero().eval(), w, dw, a);
  const Vec3<Scalar> r = k.tool_position - k.origin[N - 1];
  // Fixed-size halves, not a comma initialiser: that writes through a block of
  // run-time size, whose unreachable 4-wide loop GCC 12 reports as an
  // out-of-bounds read (-Warray-bounds) once AVX is on (OSFTDE_HOST_ISA).
  Vec<Scalar, 6> out;
  out.template head<3>() = a[N - 1] + dw[N - 1].cross(r) + w[N - 1].cross(w[N - 1].cross(r));
  out.template tail<3>() = dw[N - 1];
  return out;
}

// Recursive Newton-Euler: tau = A(q) qdd + b(q, qd) + gravity_scale * g(q).
template <typename Scalar, int N>
Vec<Scalar, N> inverse_dynamics(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k,
                                const Vec<Scalar, N>& qd, const Vec<Scalar, N>& qdd, Scalar gravity_scale = Scalar(1)) {
  std::array<Vec3<Scalar>, N> w, dw, a;
  detail::spatial_forward_pass<Scalar, N>(m, k, qd, qdd, Vec3<Scalar>(-gravity_scale * m.gravity), w, dw, a);
  Vec<Scalar, N> tau;
  Vec3<Scalar> f_child = Vec3<Scalar>::Zero(), n_child = Vec3<Scalar>::Zero();
  for (int i = N - 1; i >= 0; --i) {
    const Vec3<Scalar> rc = k.rotation[i] * m.com[i];  // c_i - o_i
    const Vec3<Scalar> a_com = a[i] + dw[i].cross(rc) + w[i].cross(w[i].cross(rc));
    const Mat3<Scalar> inertia_world = k.rotation[i] * m.inertia[i] * k.rotation[i].transpose();
    const Vec3<Scalar> f_inertial = m.mass[i] * a_com;
    const Vec3<Scalar> r_child = i + 1 < N ? Vec3<Scalar>(k.origin[i + 1] - k.origin[i]) : Vec3<Scalar>::Zero();
    const Vec3<Scalar> f = f_inertial + f_child;
    const Vec3<Scalar> n = inertia_world * dw[i] + w[i].cross(inertia_world * w[i]) + rc.cross(f_inertial) +
                           r_child.cross(f_child) + n_child;
    tau(i) = m.type[i] == JointType::revolute ? k.joint_axis[i].dot(n) : k.joint_axis[i].dot(f);
    f_child = f;
    n_child = n;
  }
  return tau;
}

template <typename Scalar, int N>
Vec<Scalar, N> nonlinear_effects(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k,
                                 const Vec<Scalar, N>& qd) {
  return inverse_dynamics(m, k, qd, Vec<Scalar, N>::Zero().eval());
}

template <typename Scalar, int N>
Vec<Scalar, N> gravity_torque(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k) {
  const Vec<Scalar, N> zero = Vec<Scalar, N>::Zero();
  return inverse_dynamics(m, k, zero, zero);
}

// Composite-rigid-body algorithm. Composite body j (links j..N-1) has mass M,
// centre of mass c and rotational inertia I_c about c. A unit q-ddot_j moves it
// rigidly: revolute, angular acceleration z_j and force M z_j x (c - o_j);
// prismatic, force M z_j. Its moment about o_i is I_c alpha + (c - o_i) x F,
// projected on joint i's axis (revolute) or its force on the axis (prismatic).
template <typename Scalar, int N>
Mat<Scalar, N, N> mass_matrix(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k) {
  Mat<Scalar, N, N> a;
  Scalar mass = Scalar(0);
  Vec3<Scalar> first_moment = Vec3<Scalar>::Zero();    // sum m c
  Mat3<Scalar> inertia_origin = Mat3<Scalar>::Zero();  // rotational inertia about the world origin
  for (int j = N - 1; j >= 0; --j) {
    const Vec3<Scalar> c = k.origin[j] + k.rotation[j] * m.com[j];
    mass += m.mass[j];
    first_moment += m.mass[j] * c;
    inertia_origin += k.rotation[j] * m.inertia[j] * k.rotation[j].transpose() +
                      m.mass[j] * (c.squaredNorm() * Mat3<Scalar>::Identity() - c * c.transpose());
    const Vec3<Scalar> cc = first_moment / mass;
    const Mat3<Scalar> inertia_com =
        inertia_origin - mass * (cc.squaredNorm() * Mat3<Scalar>::Identity() - cc * cc.transpose());
    const Vec3<Scalar>& zj = k.joint_axis[j];
    Vec3<Scalar> force, torque_about_c;
    if (m.type[j] == JointType::revolute) {
      force = mass * zj.cross(cc - k.origin[j]);
      torque_about_c = inertia_com * zj;
    } else {
      force = mass * zj;
      torque_about_c.setZero();
    }
    for (int i = 0; i <= j; ++i) {
      const Vec3<Scalar>& zi = k.joint_axis[i];
      a(i, j) = m.type[i] == JointType::revolute ? zi.dot(torque_about_c + (cc - k.origin[i]).cross(force))
                                                 : zi.dot(force);
      a(j, i) = a(i, j);
    }
  }
  return a;
}

template <typename Scalar, int N>
Scalar mechanical_energy(const SpatialChain<Scalar, N>& m, const SpatialKinematics<Scalar, N>& k,
                         const Vec<Scalar, N>& qd) {
  Scalar e = Scalar(0);
  Vec3<Scalar> w = Vec3<Scalar>::Zero(), v = Vec3<Scalar>::Zero(), o_prev = Vec3<Scalar>::Zero();
  for (int i = 0; i < N; ++i) {
    v = v + w.cross(k.origin[i] - o_prev);
    if (m.type[i] == JointType::revolute) w = w + k.joint_axis[i] * qd(i); else v = v + k.joint_axis[i] * qd(i);
    const Vec3<Scalar> rc = k.rotation[i] * m.com[i];
    const Vec3<Scalar> vc = v + w.cross(rc);
    const Mat3<Scalar> iw = k.rotation[i] * m.inertia[i] * k.rotation[i].transpose();
    e += Scalar(0.5) * m.mass[i] * vc.squaredNorm() + Scalar(0.5) * w.dot(iw * w) -
         m.mass[i] * m.gravity.dot(k.origin[i] + rc);
    o_prev = k.origin[i];
  }
  return e;
}

// Fixed transform of a modified (Craig) Denavit-Hartenberg row: RotX(alpha)
// TransX(a), then TransZ(d), which commutes with the joint's RotZ(theta).
template <typename Scalar, int N>
void set_modified_dh(SpatialChain<Scalar, N>& m, int i, Scalar a, Scalar d, Scalar alpha) {
  using std::cos;
  using std::sin;
  Mat3<Scalar> rx;
  rx << Scalar(1), Scalar(0), Scalar(0), Scalar(0), cos(alpha), -sin(alpha), Scalar(0), sin(alpha), cos(alpha);
  m.tree_rotation[i] = rx;
  m.tree_translation[i] = Vec3<Scalar>(a, Scalar(0), Scalar(0)) + rx * Vec3<Scalar>(Scalar(0), Scalar(0), d);
  m.axis[i] = Vec3<Scalar>::UnitZ();
}

}  // namespace osftde
