// The nominal inertia A_bar of OSFTDE as the firmware receives it: plain
// constexpr data in a header generated offline by targets/nominal_inertia_tool
// (the search and its stability check are host-only:
// sim/include/osftde/sim/nominal_inertia_design.hpp).
#pragma once

#include "osftde/types.hpp"

namespace osftde {

// The form in which the offline tool hands A_bar to the firmware: plain
// constexpr data in a generated header (row-major matrices).
template <int N>
struct NominalInertiaTable {
  const char* model;           // which robot model the grid was evaluated on
  const char* shape;           // what A_0 was (e.g. "A(q_center)")
  const char* criterion;       // the norm the scale was chosen by
  double scale;                // s, A_bar = s A_0
  double worst_energy_norm;    // max over the grid, at s
  double worst_norm2;          // max over the grid, at s
  double admissible_min;       // criterion < 1 over the grid for admissible_min < s < admissible_max
  double admissible_max;
  double norm2_half_width_deg; // largest box around the centre where ||.||_2 < 1 holds at s
  double grid_half_width_deg;
  int grid_points;
  double center[N];            // [rad]
  double nominal_inertia[N * N];
  double nominal_inertia_inverse[N * N];
};

template <typename Scalar, int N>
Mat<Scalar, N, N> table_matrix(const double (&rowmajor)[N * N]) {
  Mat<Scalar, N, N> m;
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) m(r, c) = static_cast<Scalar>(rowmajor[r * N + c]);
  return m;
}

}  // namespace osftde
