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

namespace osftde {

// Beyond the paper: a configuration-scheduled A_bar. One constant A_bar serves
// a region around the posture it was chosen at; the schedule is a table of
// A_bar and A_bar^-1 over a regular grid of cells in the joints that change
// A(q) the most, each cell's pair chosen, inverted and checked by the
// stability condition offline (targets/nominal_inertia_tool --schedule-*:
// A_bar_c = s_c A(q_c) at the cell's centre, ||I - A^-1(q) A_bar_c|| < 1 in the
// energy norm over the cell widened by the hysteresis on each side; the tool
// emits no table with an inadmissible cell). The controller selects the cell
// of the measured posture each step (OsftdeController::Config::schedule): no
// inversion online, the table is constexpr data (ROM).
inline constexpr int kMaxScheduledJoints = 3;

template <int N>
struct NominalInertiaSchedule {
  const char* model;                              // which robot model the cells were evaluated on
  const char* criterion;                          // the norm each cell's scale was chosen by
  int dims;                                       // scheduled joints, 1..kMaxScheduledJoints
  int joint[kMaxScheduledJoints];                 // their indices in q
  double lower[kMaxScheduledJoints];              // the grid's lower corner [rad]
  double cell_width[kMaxScheduledJoints];         // [rad]
  int cells[kMaxScheduledJoints];                 // cells along each scheduled joint
  double hysteresis;                              // [rad]: a cell is left only this far beyond its edge
  int cell_count;                                 // the product of cells[]; cell index i0 + cells0 (i1 + cells1 i2)
  double worst_energy_norm;                       // the largest of the cells' worst cases (each < 1)
  const double* scale;                            // [cell_count] s_c
  const double* cell_worst_energy_norm;           // [cell_count] max over the widened cell
  const double* nominal_inertia;                  // [cell_count * N * N] A_bar_c, row-major
  const double* nominal_inertia_inverse;          // [cell_count * N * N] A_bar_c^-1, row-major
};

// The cell whose box holds q (the edge cells extend beyond the grid).
template <typename Scalar, int N>
int schedule_cell(const NominalInertiaSchedule<N>& s, const Vec<Scalar, N>& q) {
  int cell = 0, stride = 1;
  for (int d = 0; d < s.dims; ++d) {
    const double x = (static_cast<double>(q(s.joint[d])) - s.lower[d]) / s.cell_width[d];
    const int last = s.cells[d] - 1;
    int i = 0;  // below the grid (or NaN): the first cell
    if (x >= 1.0) i = x >= static_cast<double>(last) ? last : static_cast<int>(x);  // floor for x >= 0
    cell += i * stride;
    stride *= s.cells[d];
  }
  return cell;
}

// Whether q lies within cell `cell` widened by the hysteresis (outwards
// unbounded for the edge cells): the posture has not left the cell.
template <typename Scalar, int N>
bool schedule_cell_holds(const NominalInertiaSchedule<N>& s, int cell, const Vec<Scalar, N>& q) {
  for (int d = 0; d < s.dims; ++d) {
    const int i = cell % s.cells[d];
    cell /= s.cells[d];
    const double x = static_cast<double>(q(s.joint[d]));
    const double lo = s.lower[d] + i * s.cell_width[d] - s.hysteresis;
    const double hi = s.lower[d] + (i + 1) * s.cell_width[d] + s.hysteresis;
    if ((i > 0 && !(x >= lo)) || (i < s.cells[d] - 1 && !(x <= hi))) return false;
  }
  return true;
}

// Cell `cell`'s matrix of a table's row-major cell array (nominal_inertia or
// nominal_inertia_inverse).
template <typename Scalar, int N>
Mat<Scalar, N, N> schedule_matrix(const double* rowmajor_cells, int cell) {
  Mat<Scalar, N, N> m;
  const double* p = rowmajor_cells + static_cast<long>(cell) * N * N;
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) m(r, c) = static_cast<Scalar>(p[r * N + c]);
  return m;
}

// The centre of cell `cell` in the scheduled joints (others from q_other).
template <int N>
Vec<double, N> schedule_cell_centre(const NominalInertiaSchedule<N>& s, int cell, Vec<double, N> q_other) {
  for (int d = 0; d < s.dims; ++d) {
    const int i = cell % s.cells[d];
    cell /= s.cells[d];
    q_other(s.joint[d]) = s.lower[d] + (i + 0.5) * s.cell_width[d];
  }
  return q_other;
}

}  // namespace osftde
