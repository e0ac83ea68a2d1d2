// Helpers shared by the suites. Include after Eigen and standard headers and
// before CppUTest's (its leak detector redefines new).
#pragma once

#include <random>

#include "osftde/types.hpp"

namespace osftde::test {

template <int N>
Vec<double, N> random_vec(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Vec<double, N> v;
  for (int i = 0; i < N; ++i) v(i) = u(rng);
  return v;
}

template <int N>
Mat<double, N, N> random_spd(std::mt19937& rng, double min_eig) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat<double, N, N> b;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) b(i, j) = u(rng);
  return b * b.transpose() + min_eig * Mat<double, N, N>::Identity();
}

template <typename A, typename B>
double max_abs_diff(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

}  // namespace osftde::test
