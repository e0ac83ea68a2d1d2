// Prioritised task hierarchy of the Operational Space Formulation
// (OSFTDE paper, eqs. (4)-(8), (12)-(14)), for any number k of tasks, each of
// its own compile-time dimension m_i.
//
// The hierarchy is metric-agnostic: it is given the inverse of the inertia it
// is consistent with. OSFTDE passes the constant nominal inverse A_bar^-1
// (computed offline), the model-based OSF passes A_hat(q)^-1, and the
// pseudo-inverse baseline passes the identity (Moore-Penrose projectors).
#pragma once

#include <tuple>
#include <type_traits>
#include <utility>

#include "osftde/linalg.hpp"
#include "osftde/types.hpp"

namespace osftde {

template <typename Scalar, int N, int M>
struct TaskLevel {
  static constexpr int dim = M;
  Mat<Scalar, M, N> jacobian = Mat<Scalar, M, N>::Zero();                  // J_i = dx_i/dq
  Mat<Scalar, M, N> task_consistent_jacobian = Mat<Scalar, M, N>::Zero();  // J_i|prev(i) = J_i N_prev(i)
  Mat<Scalar, M, M> task_inertia = Mat<Scalar, M, M>::Zero();              // Lambda_i|prev(i), eq. (12)
  Mat<Scalar, N, M> dynamically_consistent_inverse = Mat<Scalar, N, M>::Zero();  // J_i|prev(i)^{A+}, eq. (14)
  int damped_directions = 0;   // directions of Lambda's inverse below the damping threshold (near or at a singular task)
  Scalar conditioning = Scalar(1);  // telemetry: smallest eigenvalue (a lower bound) of Lambda's inverse over its trace
};

template <typename Scalar, int N, int... Dims>
class TaskHierarchy {
 public:
  static constexpr int dof = N;
  static constexpr int levels = static_cast<int>(sizeof...(Dims));
  static_assert(levels >= 1, "a hierarchy has at least one task");

  using Levels = std::tuple<TaskLevel<Scalar, N, Dims>...>;

  template <int I>
  auto& level() { return std::get<I>(levels_); }
  template <int I>
  const auto& level() const { return std::get<I>(levels_); }

  // The projectors are never formed on the control path. Unrolling (8) from
  // N_prev(1) = I gives
  //   N_prev(i) = I - sum_{j<i} J_j|prev(j)^{A+} J_j|prev(j),
  // so each is applied through the levels' m_j-column factors instead of as an
  // N x N matrix. I = levels is N_prev(k+1), the null space left by all k tasks.

  // N_prev(I), formed on request (checks, tests).
  template <int I>
  Mat<Scalar, N, N> null_space_projector() const {
    static_assert(I >= 0 && I <= levels, "N_prev(i) exists for i = 1..k+1 (I = 0..k)");
    Mat<Scalar, N, N> n = Mat<Scalar, N, N>::Identity();
    for_each_level_below<I>([&](const auto& level) {
      n.noalias() -= level.dynamically_consistent_inverse * level.task_consistent_jacobian;
    });
    return n;
  }
  Mat<Scalar, N, N> residual_null_space_projector() const { return null_space_projector<levels>(); }

  // N_prev(I)^T f = f - sum_{j<I} J_j|prev(j)^T (J_j|prev(j)^{A+ T} f):
  // 2 sum_j m_j N multiply-adds instead of forming N_prev and its N x N product.
  template <int I>
  Vec<Scalar, N> null_space_projector_transpose_times(const Vec<Scalar, N>& f) const {
    static_assert(I >= 0 && I <= levels, "N_prev(i) exists for i = 1..k+1 (I = 0..k)");
    Vec<Scalar, N> out = f;
    for_each_level_below<I>([&](const auto& level) {
      using LevelVec = Vec<Scalar, std::decay_t<decltype(level)>::dim>;
      const LevelVec g = level.dynamically_consistent_inverse.transpose() * f;
      out.noalias() -= level.task_consistent_jacobian.transpose() * g;
    });
    return out;
  }
  Vec<Scalar, N> residual_null_space_projector_transpose_times(const Vec<Scalar, N>& f) const {
    return null_space_projector_transpose_times<levels>(f);
  }

  // Set every J_i first (level<I>().jacobian), then call update with the
  // inverse inertia of the metric. Computes, in priority order:
  //   J_i|prev(i) = J_i N_prev(i)
  //   Lambda_i|prev(i) = [J_i|prev(i) A^-1 J_i|prev(i)^T]^-1            (12)
  //   J_i|prev(i)^{A+} = A^-1 J_i|prev(i)^T Lambda_i|prev(i)            (14)
  // with J_i N_prev(i) = J_i - sum_{j<i} (J_i J_j|prev(j)^{A+}) J_j|prev(j)
  // by (8) unrolled (above): 2 m_i m_j N multiply-adds per higher level j
  // instead of the N x N projector update and the m_i x N x N product.
  // The damping threshold of the task inertias (damped_task_inertia's
  // `threshold`: directions whose singular value of J_i|prev(i) A^-1/2 is
  // below it times |J_i|prev(i) A^-1/2|_F are damped); 1e-3 unless set. A
  // threshold outside (0, 1) (or NaN) is refused: false, the threshold kept.
  bool set_damping_threshold(Scalar threshold) {
    if (!(threshold > Scalar(0) && threshold < Scalar(1))) return false;
    damping_threshold_ = threshold;
    return true;
  }
  Scalar damping_threshold() const { return damping_threshold_; }

  void update(const Mat<Scalar, N, N>& inertia_inverse) {
    update_levels(inertia_inverse, std::make_index_sequence<sizeof...(Dims)>{});
  }

  // Applies f(level, index_constant) to each level in priority order.
  template <typename F>
  void for_each_level(F&& f) {
    for_each_impl(f, std::make_index_sequence<sizeof...(Dims)>{});
  }
  template <typename F>
  void for_each_level(F&& f) const {
    for_each_impl(f, std::make_index_sequence<sizeof...(Dims)>{});
  }

 private:
  template <typename F, std::size_t... I>
  void for_each_impl(F& f, std::index_sequence<I...>) {
    (f(std::get<I>(levels_), std::integral_constant<int, static_cast<int>(I)>{}), ...);
  }
  template <typename F, std::size_t... I>
  void for_each_impl(F& f, std::index_sequence<I...>) const {
    (f(std::get<I>(levels_), std::integral_constant<int, static_cast<int>(I)>{}), ...);
  }

  template <std::size_t... I>
  void update_levels(const Mat<Scalar, N, N>& inertia_inverse, std::index_sequence<I...>) {
    (update_level<I>(std::get<I>(levels_), inertia_inverse), ...);
  }

  // Applies f(level) to the levels j < I, in priority order.
  template <int I, typename F>
  void for_each_level_below(F&& f) const {
    for_each_below_impl(f, std::make_index_sequence<static_cast<std::size_t>(I)>{});
  }
  template <typename F, std::size_t... J>
  void for_each_below_impl(F& f, std::index_sequence<J...>) const {
    (f(std::get<J>(levels_)), ...);
  }

  template <std::size_t I, int M>
  void update_level(TaskLevel<Scalar, N, M>& t, const Mat<Scalar, N, N>& inertia_inverse) {
    t.task_consistent_jacobian = t.jacobian;  // J_i N_prev(i), N_prev(1) = I
    for_each_level_below<static_cast<int>(I)>([&](const auto& higher) {
      using Higher = std::decay_t<decltype(higher)>;
      const Mat<Scalar, M, Higher::dim> coupling = t.jacobian * higher.dynamically_consistent_inverse;
      t.task_consistent_jacobian.noalias() -= coupling * higher.task_consistent_jacobian;
    });
    const Mat<Scalar, N, M> ainv_jt = inertia_inverse * t.task_consistent_jacobian.transpose();
    const Mat<Scalar, M, M> lambda_inverse = t.task_consistent_jacobian * ainv_jt;
    // Scale of J A^-1 J^T before projection, so that a task the higher ones
    // have used up (lambda_inverse ~ round-off) is recognised as singular.
    const Scalar reference = t.jacobian.rowwise().squaredNorm().maxCoeff() * inertia_inverse.diagonal().maxCoeff();
    t.damped_directions =
        damped_task_inertia<Scalar, M>(lambda_inverse, reference, t.task_inertia, t.conditioning, damping_threshold_);
    t.dynamically_consistent_inverse.noalias() = ainv_jt * t.task_inertia;
  }

  Levels levels_{};
  Scalar damping_threshold_ = PseudoInverseSettings<Scalar>().relative_threshold;
};

}  // namespace osftde
