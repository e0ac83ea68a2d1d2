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
  Mat<Scalar, N, N> null_space_projector = Mat<Scalar, N, N>::Identity();  // N_prev(i), eq. (8)
  Mat<Scalar, M, N> task_consistent_jacobian = Mat<Scalar, M, N>::Zero();  // J_i|prev(i) = J_i N_prev(i)
  Mat<Scalar, M, M> task_inertia = Mat<Scalar, M, M>::Zero();              // Lambda_i|prev(i), eq. (12)
  Mat<Scalar, N, M> dynamically_consistent_inverse = Mat<Scalar, N, M>::Zero();  // J_i|prev(i)^{A+}, eq. (14)
  int dropped_directions = 0;                   // rank lost in Lambda's inverse (singular task)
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

  // Projector into the null space left by all k tasks, N_prev(k+1) = N_prev(k) -
  // J_k|prev(k)^{A+} J_k|prev(k). Formed on request (checks, tests); update()
  // does not form it, the control path applies its transpose to a vector below.
  Mat<Scalar, N, N> residual_null_space_projector() const {
    const auto& last = std::get<levels - 1>(levels_);
    Mat<Scalar, N, N> residual = last.null_space_projector;
    residual.noalias() -= last.dynamically_consistent_inverse * last.task_consistent_jacobian;
    return residual;
  }

  // N_prev(k+1)^T f = f - sum_i J_i|prev(i)^T (J_i|prev(i)^{A+ T} f), by (8)
  // unrolled: 4 sum_i m_i N multiply-adds instead of the N x N product.
  Vec<Scalar, N> residual_null_space_projector_transpose_times(const Vec<Scalar, N>& f) const {
    Vec<Scalar, N> out = f;
    for_each_level([&](const auto& level, auto) {
      using LevelVec = Vec<Scalar, std::decay_t<decltype(level)>::dim>;
      const LevelVec g = level.dynamically_consistent_inverse.transpose() * f;
      out.noalias() -= level.task_consistent_jacobian.transpose() * g;
    });
    return out;
  }

  // Set every J_i first (level<I>().jacobian), then call update with the
  // inverse inertia of the metric. Computes, in priority order:
  //   J_i|prev(i) = J_i N_prev(i)
  //   Lambda_i|prev(i) = [J_i|prev(i) A^-1 J_i|prev(i)^T]^-1            (12)
  //   J_i|prev(i)^{A+} = A^-1 J_i|prev(i)^T Lambda_i|prev(i)            (14)
  //   N_prev(i+1) = N_prev(i) - J_i|prev(i)^{A+} J_i|prev(i)             (8)
  // (N_prev(k+1), after the last level, only on request: see above.)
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

  template <std::size_t I, int M>
  void update_level(TaskLevel<Scalar, N, M>& t, const Mat<Scalar, N, N>& inertia_inverse) {
    if constexpr (I == 0) {  // N_prev(1) = I: its projector keeps its initial identity
      t.task_consistent_jacobian = t.jacobian;
    } else {
      t.null_space_projector = residual_;
      t.task_consistent_jacobian.noalias() = t.jacobian * residual_;
    }
    const Mat<Scalar, N, M> ainv_jt = inertia_inverse * t.task_consistent_jacobian.transpose();
    const Mat<Scalar, M, M> lambda_inverse = t.task_consistent_jacobian * ainv_jt;
    // Scale of J A^-1 J^T before projection, so that a task the higher ones
    // have used up (lambda_inverse ~ round-off) is recognised as singular.
    const Scalar reference = t.jacobian.rowwise().squaredNorm().maxCoeff() * inertia_inverse.diagonal().maxCoeff();
    t.dropped_directions = spd_inverse_or_pseudo_inverse<Scalar, M>(lambda_inverse, t.task_inertia, reference);
    t.dynamically_consistent_inverse.noalias() = ainv_jt * t.task_inertia;
    if constexpr (I + 1 < sizeof...(Dims)) {  // N_prev(i+1), for the next level
      if constexpr (I == 0) residual_.setIdentity();
      residual_.noalias() -= t.dynamically_consistent_inverse * t.task_consistent_jacobian;
    }
  }

  Levels levels_{};
  Mat<Scalar, N, N> residual_ = Mat<Scalar, N, N>::Identity();  // N_prev(i+1) while updating
};

}  // namespace osftde
