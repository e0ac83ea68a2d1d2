// Interaction with the environment, per task: which reference acceleration a
// task uses (position, impedance, implicit force, hybrid), what it reads of
// the measured wrench, and the wrench itself brought from the sensor's frame
// to the base frame and the task point. Shared by GaussController and
// OsftdeController, so each formula below is coded once.
//
// Sign convention (both papers): F_e (OSFTDE eq. 19) = F_C (Gauss eq. 34) is
// the force the tool exerts ON the environment; the environment pushes on the
// robot with -F_e, so M q-ddot + C + G = u - J^T F_C (34). A task pressing
// down onto a table (base z up) therefore measures F_e = (0, 0, -|F|).
//
// The modes and what each reads (x_i, x-dot_i come from q, q-dot):
//   position        x**_i of (21): x_id, x-dot_id, x-ddot_id, K_p, K_v. No wrench.
//   impedance       x**_i of (20) (= the Gauss paper's M_d^-1 b of (38) plus J-dot q-dot):
//                   x_id, x-dot_id, x-ddot_id, Lambda_id, B_id, K_id and the measured F_ei.
//   implicit_force  x**_i of (24)-(25): x-dot_id, x-ddot_id, Lambda_id, B_id, F_eid and the
//                   measured F_ei. Not x_id, not K_id: (23) replaced K_id (x_id - x_i) by F_eid.
//                   With a unit constraint_normal n: (24) along n only and (20) across it,
//                   n n^T x**_(24) + (I - n n^T) x**_(20): (23) holds where the environment
//                   is stiff (along n); across it (a table's plane) the task keeps its
//                   impedance, x_id and K_id, instead of drifting with the velocity error.
//   hybrid          (Gauss only, eqs. 43-46) the plane n^T x = const through the task point as
//                   the constraint A_phi = n^T J, b_phi = -n^T J-dot q-dot, motion in the plane
//                   by (21) projected on it, the force F_d n. Reads no wrench (see gauss.hpp:
//                   the law is feedforward in force; the constraint supplies the reaction).
// `sensed` false (impedance, implicit_force): F_ei is taken as zero, no sensor
// is read. In OSFTDE the time-delay estimate then absorbs the contact force as
// part of H (OsftdeController's head says what that leaves of (19) and (24)).
#pragma once

#include <cmath>
#include <tuple>
#include <type_traits>

#include "osftde/reference.hpp"
#include "osftde/spatial_tasks.hpp"
#include "osftde/step_types.hpp"
#include "osftde/task_stack.hpp"

namespace osftde {

enum class TaskMode : unsigned char { position, impedance, implicit_force, hybrid };

inline const char* to_string(TaskMode m) {
  switch (m) {
    case TaskMode::position: return "position";
    case TaskMode::impedance: return "impedance";
    case TaskMode::implicit_force: return "implicit_force";
    case TaskMode::hybrid: return "hybrid";
  }
  return "unknown";
}

// One task's interaction settings (position: the rest is not read).
template <typename Scalar, int M>
struct TaskInteraction {
  TaskMode mode = TaskMode::position;
  TargetImpedance<Scalar, M> impedance{};                  // Lambda_id, B_id, K_id (19) = M_d, D_d, P_d (Gauss 35)
  Vec<Scalar, M> desired_force = Vec<Scalar, M>::Zero();   // F_eid (23)-(24), on the environment
  Vec<Scalar, M> constraint_normal = Vec<Scalar, M>::Zero();  // hybrid, implicit_force: unit n of the plane (base frame)
  Scalar normal_force = Scalar(0);                         // hybrid: F_d = normal_force n, on the environment
  bool sensed = true;                                      // false: F_ei = 0, the sensor is not read

  bool reads_wrench() const { return sensed && (mode == TaskMode::impedance || mode == TaskMode::implicit_force); }
};

template <typename Scalar, typename... Tasks>
using TaskInteractions = std::tuple<TaskInteraction<Scalar, Tasks::dim>...>;

// Where the force/torque sensor sits in the model's tool frame (the Panda's
// tool frame is its flange: identity, zero).
template <typename Scalar>
struct SensorMount {
  Mat3<Scalar> rotation = Mat3<Scalar>::Identity();  // R of the sensor frame in the tool frame
  Vec3<Scalar> translation = Vec3<Scalar>::Zero();   // sensor origin in the tool frame [m]
};

// The measured wrench in the base frame, its moment referred to the task point
// (the tool point):  f = R_s f_s,  m_tool = R_s m_s + (p_s - p_tool) x f.
template <typename Scalar>
struct BaseWrench {
  Vec3<Scalar> force = Vec3<Scalar>::Zero();
  Vec3<Scalar> moment = Vec3<Scalar>::Zero();  // about the tool point
};

template <typename Scalar, int N>
BaseWrench<Scalar> wrench_at_task_point(const SpatialTaskContext<Scalar, N>& ctx, const SensorMount<Scalar>& mount,
                                        const WrenchMeasurement<Scalar>& w) {
  const Mat3<Scalar> r = ctx.kin.tool_rotation * mount.rotation;
  const Vec3<Scalar> offset = ctx.kin.tool_rotation * mount.translation;  // p_s - p_tool
  BaseWrench<Scalar> b;
  b.force.noalias() = r * w.force;
  b.moment.noalias() = r * w.moment;
  b.moment += offset.cross(b.force);
  return b;
}
// A context without a wrench model (the planar chains): nothing to refer.
template <typename Context, typename Scalar>
BaseWrench<Scalar> wrench_at_task_point(const Context&, const SensorMount<Scalar>&, const WrenchMeasurement<Scalar>&) {
  return BaseWrench<Scalar>{};
}

// The tasks that can take an interaction force: the tool point's position
// (the force) and orientation (the moment about the tool point).
template <typename Task>
inline constexpr bool task_takes_wrench =
    std::is_same_v<Task, ToolPositionTask> || std::is_same_v<Task, ToolOrientationTask>;

template <typename Task, typename Scalar>
Vec<Scalar, Task::dim> task_interaction_force(const BaseWrench<Scalar>& w) {
  if constexpr (std::is_same_v<Task, ToolPositionTask>) {
    return w.force;
  } else if constexpr (std::is_same_v<Task, ToolOrientationTask>) {
    return w.moment;
  } else {
    return Vec<Scalar, Task::dim>::Zero();
  }
}

// n is a unit normal (finite, |n| = 1 to 1e-6).
template <typename Scalar, int M>
bool unit_normal(const Vec<Scalar, M>& n) {
  return all_finite(n) && std::abs(static_cast<double>(n.norm()) - 1.0) < 1e-6;
}

// A task's settings make sense: position always; the other modes only on a
// task that takes a wrench, with a finite, symmetric positive definite
// Lambda_id, finite B_id, K_id and F_eid; hybrid only where allowed
// (hybrid_allowed), on the tool position, with a unit normal (to 1e-6).
template <typename Task, typename Scalar, int M>
bool task_interaction_valid(const TaskInteraction<Scalar, M>& ia, bool hybrid_allowed) {
  if constexpr (!task_takes_wrench<Task>) {
    (void)hybrid_allowed;
    return ia.mode == TaskMode::position;  // (nothing else compiled for such a task: build time)
  } else {
    if (ia.mode == TaskMode::position) return true;
    if (ia.mode == TaskMode::hybrid) {
      if (!hybrid_allowed || !std::is_same_v<Task, ToolPositionTask>) return false;
      return std::isfinite(static_cast<double>(ia.normal_force)) && unit_normal(ia.constraint_normal);
    }
    if (ia.mode == TaskMode::implicit_force && !ia.constraint_normal.isZero(0) && !unit_normal(ia.constraint_normal))
      return false;  // n: zero (force control in every direction) or unit
    const auto& z = ia.impedance;
    if (!all_finite(z.inertia) || !all_finite(z.damping) || !all_finite(z.stiffness) || !all_finite(ia.desired_force))
      return false;
    if (!z.inertia.isApprox(z.inertia.transpose())) return false;
    Eigen::LLT<Mat<Scalar, M, M>> llt(z.inertia);
    return llt.info() == Eigen::Success;
  }
}

template <typename Scalar, typename... Tasks>
bool interactions_valid(const TaskInteractions<Scalar, Tasks...>& all, bool hybrid_allowed) {
  return std::apply([&](const auto&... ia) { return (task_interaction_valid<Tasks>(ia, hybrid_allowed) && ...); }, all);
}

template <typename Scalar, typename... Tasks>
bool interactions_read_wrench(const TaskInteractions<Scalar, Tasks...>& all) {
  return std::apply([](const auto&... ia) { return (ia.reads_wrench() || ...); }, all);
}

// What a controller keeps of its interaction settings' check, in its
// constructor and set_interaction() alike.
struct InteractionCheck {
  bool valid = false;         // interactions_valid: every step latches fault_invalid_model if not
  bool reads_wrench = false;  // some task reads the measured wrench
};

template <typename Scalar, typename... Tasks>
InteractionCheck check_interactions(const TaskInteractions<Scalar, Tasks...>& all, bool hybrid_allowed) {
  return {interactions_valid<Scalar, Tasks...>(all, hybrid_allowed), interactions_read_wrench<Scalar, Tasks...>(all)};
}

// A wrench a controller can use: valid this cycle and finite.
template <typename Scalar>
bool wrench_usable(const WrenchMeasurement<Scalar>& w) {
  return w.valid && all_finite(w.force) && all_finite(w.moment);
}

// The task's F_ei as its mode reads it: the measured one (impedance,
// implicit force, sensed), zero otherwise.
template <typename Task, typename Scalar, int M>
Vec<Scalar, M> measured_task_force(const TaskInteraction<Scalar, M>& ia, const BaseWrench<Scalar>& w) {
  if (ia.reads_wrench()) return task_interaction_force<Task>(w);
  return Vec<Scalar, M>::Zero();
}

// x**_i of the task's mode, for a task with Jacobian J_i (the table at the head).
template <typename Task, typename Context, typename Scalar, int N>
Vec<Scalar, Task::dim> interaction_reference_acceleration(const Context& ctx, const Mat<Scalar, Task::dim, N>& jacobian,
                                                          const TaskReference<Scalar, Task::dim>& ref,
                                                          const PositionGains<Scalar, Task::dim>& gains,
                                                          const TaskInteraction<Scalar, Task::dim>& ia,
                                                          const Vec<Scalar, Task::dim>& interaction_force,
                                                          const Vec<Scalar, N>& qd) {
  constexpr int M = Task::dim;
  // A task that takes no wrench has only the position mode (task_interaction_valid): the
  // other laws are not compiled for it (build time).
  if constexpr (!task_takes_wrench<Task>) {
    (void)ia;
    (void)interaction_force;
    return task_reference_acceleration<Task>(ctx, jacobian, ref, gains, qd);  // (21)
  } else {
    if (ia.mode == TaskMode::position) return task_reference_acceleration<Task>(ctx, jacobian, ref, gains, qd);  // (21)
    Vec<Scalar, M> e, xd, ed;
    task_errors<Task>(ctx, jacobian, ref, qd, e, xd, ed);
    switch (ia.mode) {
      case TaskMode::impedance:
        return impedance_reference_acceleration(ia.impedance, ref.acceleration, ed, e, interaction_force);  // (20)
      case TaskMode::implicit_force: {
        const Vec<Scalar, M> force_law = implicit_force_reference_acceleration(
            ia.impedance, ref.acceleration, ed, ia.desired_force, interaction_force);  // (24)
        if (ia.constraint_normal.isZero(0)) return force_law;
        const Vec<Scalar, M> across =
            impedance_reference_acceleration(ia.impedance, ref.acceleration, ed, e, interaction_force);  // (20)
        return across + ia.constraint_normal * ia.constraint_normal.dot(force_law - across);  // (24) along n
      }
      case TaskMode::hybrid: {
        // Motion in the plane: (21) projected on it, (I - n n^T) x**. The normal
        // row then reads n^T J q-ddot = -n^T J-dot q-dot, the constraint (43).
        const Vec<Scalar, M> x_star = position_reference_acceleration(gains, ref.acceleration, ed, e);  // (21)
        return x_star - ia.constraint_normal * ia.constraint_normal.dot(x_star);
      }
      case TaskMode::position: break;
    }
    return position_reference_acceleration(gains, ref.acceleration, ed, e);
  }
}

}  // namespace osftde
