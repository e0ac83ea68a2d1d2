// Offline nominal-inertia tool: evaluates the TDE stability condition
// ||I - A(q)^-1 A_bar|| < 1 over a grid of postures of a robot model, chooses
// the scale s of A_bar = s A(q_center), reports the worst case and the
// admissible range of s, and writes A_bar and A_bar^-1 as a header of constexpr
// data for the firmware. Run at build time (see targets/CMakeLists.txt; the
// grids and criteria: cmake/paper_nominal_inertia.cmake for the paper's arm,
// cmake/panda_nominal_inertia.cmake for the Panda). N-generic: the paper's
// 3-joint planar arm and the 7-joint Panda go through the same code.
//
//   nominal_inertia_tool --model paper_arm|paper_arm_alternating_5pct|panda|panda_alternating_10pct
//       (--center DEG,...|--center-rad RAD,...) (--half-width DEG|--half-width-rad RAD) --points P
//       [--norm energy|norm2] [--norm2-box on|off] --name IDENT --out FILE.hpp
//
// With --schedule-joints it writes a configuration-scheduled A_bar instead
// (NominalInertiaSchedule, osftde/nominal_inertia_table.hpp): cells over the
// scheduled joints (--schedule-lower-deg, --schedule-width-deg,
// --schedule-cells per joint, --hysteresis-deg), each cell's A_bar_c =
// s_c A(q_c) at its centre (the other joints at --center), s_c chosen by the
// criterion over the cell widened by the hysteresis on each side (--points
// per scheduled joint; the other joints over --center +/- --half-width, one
// point when the half-width is 0, --other-points per joint if given), and refuses to write the table if any
// cell is not admissible (exit 1, naming the cells): its worst case not below
// --schedule-max-norm (default 1, the condition itself; in the energy norm a
// small enough s always meets 1, so the table's cmake asks for a margin).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "osftde/controller_common.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/nominal_inertia_design.hpp"
#include "osftde/sim/panda_model_error.hpp"
#include "osftde/spatial_chain.hpp"

namespace {
using namespace osftde;
constexpr double kDeg = kPi / 180.0;

int usage(const char* why) {
  std::fprintf(stderr,
               "nominal_inertia_tool: %s\n"
               "usage: nominal_inertia_tool --model paper_arm|paper_arm_alternating_5pct|panda|panda_alternating_10pct\n"
               "       (--center D,...|--center-rad R,...) (--half-width DEG|--half-width-rad RAD) --points P\n"
               "       [--norm energy|norm2] [--norm2-box on|off] --name IDENT --out FILE.hpp\n",
               why);
  return 2;
}

struct Options {
  std::string model_name, name, out_path, norm_name = "energy";
  std::vector<double> center;  // [rad]
  double half_width = -1.0;      // [rad]
  double half_width_deg = -1.0;  // the same in degrees, as given (or converted once)
  int points = 0;
  bool norm2_box = true;       // search the largest box where ||.||_2 < 1 (3^7 SVDs per probe on the Panda)
  // The schedule (empty: one constant A_bar).
  std::vector<double> schedule_joints, schedule_lower, schedule_width, schedule_cells;  // lower, width [rad]
  double hysteresis = 0.0;  // [rad]
  // A cell is admissible when its worst case stays below this bound (1: the
  // stability condition itself). In the energy norm some scale always
  // satisfies the condition (s -> 0 gives a norm just under 1, an estimate
  // that contracts too slowly to track), so a table asks for a margin.
  double schedule_max_norm = 1.0;
  int other_points = 0;  // grid points of the unscheduled joints per cell (0: --points)
};

bool parse_list(const std::string& v, double unit, std::vector<double>& out) {
  out.clear();
  std::stringstream s(v);
  std::string item;
  while (std::getline(s, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0') return false;
    out.push_back(x * unit);
  }
  return !out.empty();
}

// A brace list of 17-digit numbers (a row-major matrix, a vector, a list).
template <typename T>
std::string list_literal(const T* v, std::size_t n) {
  std::ostringstream s;
  s.precision(17);
  s << "{";
  for (std::size_t i = 0; i < n; ++i) s << (i ? ", " : "") << v[i];
  s << "}";
  return s.str();
}
template <typename T>
std::string list_literal(const std::vector<T>& v) { return list_literal(v.data(), v.size()); }
template <int N>
std::string matrix_literal(const Mat<double, N, N>& m) {
  const Eigen::Matrix<double, N, N, Eigen::RowMajor> r = m;
  return list_literal(r.data(), N * N);
}
template <int N>
std::string vector_literal(const Vec<double, N>& v) { return list_literal(v.data(), N); }

template <int N>
std::string degrees(const Vec<double, N>& q) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << "(";
  for (int i = 0; i < N; ++i) s << (i ? ", " : "") << q(i) / kDeg;
  s << ")";
  return s.str();
}

// The configuration-scheduled A_bar: every cell chosen and checked, the table
// written only if every cell is admissible.
// A(q) of the model.
template <typename Model>
Mat<double, Model::dof, Model::dof> model_inertia(const Model& model, const Vec<double, Model::dof>& q) {
  typename model_traits<Model>::Kinematics kin;
  forward_kinematics(model, q, kin);
  return mass_matrix(model, kin);
}

template <typename Model>
int run_schedule(const Model& model, const Options& o, const Vec<double, Model::dof>& center, TdeNorm norm) {
  constexpr int N = Model::dof;
  const int dims = static_cast<int>(o.schedule_joints.size());
  if (dims < 1 || dims > kMaxScheduledJoints || static_cast<int>(o.schedule_lower.size()) != dims ||
      static_cast<int>(o.schedule_width.size()) != dims || static_cast<int>(o.schedule_cells.size()) != dims)
    return usage("--schedule-joints, -lower-deg, -width-deg and -cells need one entry per scheduled joint (1..3)");
  NominalInertiaSchedule<N> s{};
  s.dims = dims;
  s.hysteresis = o.hysteresis;
  s.cell_count = 1;
  for (int d = 0; d < dims; ++d) {
    s.joint[d] = static_cast<int>(o.schedule_joints[d]);
    s.lower[d] = o.schedule_lower[d];
    s.cell_width[d] = o.schedule_width[d];
    s.cells[d] = static_cast<int>(o.schedule_cells[d]);
    if (s.joint[d] < 0 || s.joint[d] >= N || s.cells[d] < 1 || !(s.cell_width[d] > 2.0 * s.hysteresis))
      return usage("a scheduled joint out of range, fewer than one cell, or a cell not wider than twice the hysteresis");
    s.cell_count *= s.cells[d];
  }
  auto inertia_at = [&](const Vec<double, N>& q) { return model_inertia(model, q); };

  std::vector<double> scale, worst, a_bar, a_bar_inverse;
  std::vector<int> refused;
  double worst_all = 0.0;
  std::printf("scheduled nominal inertia '%s' for model %s: %d cells over joints", o.name.c_str(),
              o.model_name.c_str(), s.cell_count);
  for (int d = 0; d < dims; ++d)
    std::printf(" %d [%.1f, %.1f] deg (%d x %.1f deg)", s.joint[d] + 1, s.lower[d] / kDeg,
                (s.lower[d] + s.cells[d] * s.cell_width[d]) / kDeg, s.cells[d], s.cell_width[d] / kDeg);
  std::printf(", hysteresis %.2f deg, criterion %s over each cell widened by it\n", s.hysteresis / kDeg,
              o.norm_name.c_str());
  for (int c = 0; c < s.cell_count; ++c) {
    const Vec<double, N> qc = schedule_cell_centre<N>(s, c, center);
    PostureGrid<double, N> grid{center - Vec<double, N>::Constant(o.half_width),
                                center + Vec<double, N>::Constant(o.half_width), o.points};
    if (o.half_width == 0.0) grid.joint_points.fill(1);
    else if (o.other_points > 0) grid.joint_points.fill(o.other_points);
    for (int d = 0; d < dims; ++d) {
      const int j = s.joint[d];
      grid.lower(j) = qc(j) - 0.5 * s.cell_width[d] - s.hysteresis;
      grid.upper(j) = qc(j) + 0.5 * s.cell_width[d] + s.hysteresis;
      grid.joint_points[j] = o.points;
    }
    const Mat<double, N, N> shape = inertia_at(qc);
    const NominalInertiaReport<double, N> r = choose_nominal_inertia<double, N>(inertia_at, grid, shape, norm);
    const double w = worst_tde_norm<double, N>(inertia_at, grid, shape, r.scale, TdeNorm::energy);
    const bool admissible = r.admissible && r.worst_norm < o.schedule_max_norm;
    std::printf("  cell %3d at %s deg: s = %.4f, worst %s norm %.4f (energy %.4f)%s\n", c, degrees<N>(qc).c_str(),
                r.scale, o.norm_name.c_str(), r.worst_norm, w, admissible ? "" : "  NOT admissible");
    if (!admissible) refused.push_back(c);
    worst_all = std::max(worst_all, w);
    scale.push_back(r.scale);
    worst.push_back(w);
    for (int i = 0; i < N; ++i)
      for (int k = 0; k < N; ++k) {
        a_bar.push_back(r.nominal_inertia(i, k));
        a_bar_inverse.push_back(r.nominal_inertia_inverse(i, k));
      }
  }
  if (!refused.empty()) {
    std::fprintf(stderr,
                 "nominal_inertia_tool: %zu of %d cells violate the %s condition (worst case not below %.3g; first: "
                 "cell %d); refusing to emit %s\n",
                 refused.size(), s.cell_count, o.norm_name.c_str(), o.schedule_max_norm, refused.front(),
                 o.out_path.c_str());
    return 1;
  }
  const std::size_t rom = (2 + 2 * N * N) * sizeof(double) * static_cast<std::size_t>(s.cell_count);
  std::printf("  every cell admissible, worst %.4f; table %zu bytes of constexpr data\n", worst_all, rom);

  std::ofstream f(o.out_path);
  f.precision(17);
  const std::string& n = o.name;
  std::vector<int> joints(s.joint, s.joint + dims), cells(s.cells, s.cells + dims);
  std::vector<double> lower(s.lower, s.lower + dims), width(s.cell_width, s.cell_width + dims);
  f << "// Generated by targets/nominal_inertia_tool (a configuration-scheduled A_bar); do not edit.\n"
    << "#pragma once\n#include \"osftde/nominal_inertia_table.hpp\"\n"
    << "namespace osftde::generated {\n"
    << "inline constexpr double " << n << "_scale[" << s.cell_count << "] = " << list_literal(scale) << ";\n"
    << "inline constexpr double " << n << "_worst_energy_norm[" << s.cell_count << "] = " << list_literal(worst) << ";\n"
    << "inline constexpr double " << n << "_nominal_inertia[" << a_bar.size() << "] = " << list_literal(a_bar) << ";\n"
    << "inline constexpr double " << n << "_nominal_inertia_inverse[" << a_bar_inverse.size()
    << "] = " << list_literal(a_bar_inverse) << ";\n"
    << "inline constexpr NominalInertiaSchedule<" << N << "> " << n << " = {\n"
    << "    \"" << o.model_name << "\", \"" << o.norm_name << "\", " << dims << ", " << list_literal(joints) << ", "
    << list_literal(lower) << ", " << list_literal(width) << ", " << list_literal(cells) << ",\n"
    << "    " << s.hysteresis << ", " << s.cell_count << ", " << worst_all << ", " << n << "_scale, " << n
    << "_worst_energy_norm, " << n << "_nominal_inertia, " << n << "_nominal_inertia_inverse};\n"
    << "}  // namespace osftde::generated\n";
  return f ? 0 : 1;
}

// The search, the report and the header for a model of N joints.
template <typename Model>
int run(const Model& model, const Options& o) {
  constexpr int N = Model::dof;
  if (static_cast<int>(o.center.size()) != N)
    return usage(("--center needs " + std::to_string(N) + " comma-separated angles for this model").c_str());
  Vec<double, N> center;
  for (int i = 0; i < N; ++i) center(i) = o.center[i];
  const TdeNorm norm = o.norm_name == "energy" ? TdeNorm::energy : TdeNorm::norm2;
  if (!o.schedule_joints.empty()) return run_schedule(model, o, center, norm);

  auto inertia_at = [&](const Vec<double, N>& q) { return model_inertia(model, q); };
  const Vec<double, N> hw = Vec<double, N>::Constant(o.half_width);
  const PostureGrid<double, N> grid{center - hw, center + hw, o.points};
  const Mat<double, N, N> shape = inertia_at(center);
  const NominalInertiaReport<double, N> r = choose_nominal_inertia<double, N>(inertia_at, grid, shape, norm);
  const double worst_energy = worst_tde_norm<double, N>(inertia_at, grid, shape, r.scale, TdeNorm::energy);
  const double worst_norm2 = worst_tde_norm<double, N>(inertia_at, grid, shape, r.scale, TdeNorm::norm2);

  // Largest box (same point density) around the centre where ||.||_2 < 1 at s
  // (-1 in the header when not searched).
  double lo = -1.0;
  if (o.norm2_box) {
    lo = 0.0;
    double hi = o.half_width_deg > 0 ? o.half_width_deg : 1.0;
    auto norm2_ok = [&](double w) {
      const Vec<double, N> h = Vec<double, N>::Constant(w * kDeg);
      return worst_tde_norm<double, N>(inertia_at, PostureGrid<double, N>{center - h, center + h, o.points}, shape,
                                       r.scale, TdeNorm::norm2) < 1.0;
    };
    while (norm2_ok(hi) && hi < 180.0) hi *= 2.0;
    for (int it = 0; it < 30; ++it) (norm2_ok(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
  }

  std::printf("nominal inertia '%s' for model %s, A_bar = s A(q_c), q_c = %s deg\n", o.name.c_str(),
              o.model_name.c_str(), degrees<N>(center).c_str());
  std::printf("  grid: +/- %.4g deg (%.4g rad) per joint, %d points per joint (%ld postures), criterion %s\n",
              o.half_width_deg, o.half_width, o.points, grid.size(), o.norm_name.c_str());
  std::printf("  chosen s = %.4f; worst over grid: energy norm %.4f, 2-norm %.4f at q = %s deg\n", r.scale,
              worst_energy, worst_norm2, degrees<N>(r.worst_posture).c_str());
  if (r.admissible)
    std::printf("  admissible scales (%s < 1 everywhere): %.4f < s < %.4f\n", o.norm_name.c_str(), r.admissible_min,
                r.admissible_max);
  else
    std::printf("  NOT admissible: no scale keeps the %s condition below 1 on this grid\n", o.norm_name.c_str());
  if (o.norm2_box) std::printf("  ||I - A^-1 A_bar||_2 < 1 holds within +/- %.1f deg of q_c at this s\n", lo);
  if (!r.admissible) {
    std::fprintf(stderr, "nominal_inertia_tool: condition violated; refusing to emit %s\n", o.out_path.c_str());
    return 1;
  }

  std::ofstream f(o.out_path);
  f.precision(17);
  f << "// Generated by targets/nominal_inertia_tool; do not edit.\n"
    << "#pragma once\n#include \"osftde/nominal_inertia_table.hpp\"\n"
    << "namespace osftde::generated {\n"
    << "inline constexpr NominalInertiaTable<" << N << "> " << o.name << " = {\n"
    << "    \"" << o.model_name << "\", \"A(q_center)\", \"" << o.norm_name << "\",\n"
    << "    " << r.scale << ", " << worst_energy << ", " << worst_norm2 << ", " << r.admissible_min << ", "
    << r.admissible_max << ", " << lo << ", " << o.half_width_deg << ", " << o.points << ",\n"
    << "    " << vector_literal<N>(center) << ",\n"
    << "    " << matrix_literal<N>(r.nominal_inertia) << ",\n"
    << "    " << matrix_literal<N>(r.nominal_inertia_inverse) << "};\n"
    << "}  // namespace osftde::generated\n";
  return f ? 0 : 1;
}
}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    const std::string v = argv[++i];
    if (a == "--model") o.model_name = v;
    else if (a == "--name") o.name = v;
    else if (a == "--out") o.out_path = v;
    else if (a == "--norm") o.norm_name = v;
    else if (a == "--half-width") {
      o.half_width_deg = std::atof(v.c_str());
      o.half_width = o.half_width_deg * kDeg;
    } else if (a == "--half-width-rad") {
      o.half_width = std::atof(v.c_str());
      o.half_width_deg = o.half_width / kDeg;
    }
    else if (a == "--points") o.points = std::atoi(v.c_str());
    else if (a == "--norm2-box") {
      if (v != "on" && v != "off") return usage("--norm2-box is on or off");
      o.norm2_box = v == "on";
    } else if (a == "--schedule-joints" || a == "--schedule-cells") {
      // 1-based joint numbers on the command line, as in the README
      if (!parse_list(v, 1.0, a == "--schedule-joints" ? o.schedule_joints : o.schedule_cells))
        return usage((a + " needs comma-separated numbers").c_str());
      if (a == "--schedule-joints")
        for (double& j : o.schedule_joints) j -= 1.0;
    } else if (a == "--schedule-lower-deg" || a == "--schedule-width-deg") {
      if (!parse_list(v, kDeg, a == "--schedule-lower-deg" ? o.schedule_lower : o.schedule_width))
        return usage((a + " needs comma-separated numbers").c_str());
    } else if (a == "--other-points") {
      o.other_points = std::atoi(v.c_str());
    } else if (a == "--schedule-max-norm") {
      o.schedule_max_norm = std::atof(v.c_str());
    } else if (a == "--hysteresis-deg") {
      o.hysteresis = std::atof(v.c_str()) * kDeg;
    } else if (a == "--center" || a == "--center-rad") {
      if (!parse_list(v, a == "--center" ? kDeg : 1.0, o.center))
        return usage((a + " needs comma-separated numbers").c_str());
    } else {
      return usage(("unknown option " + a).c_str());
    }
  }
  if (o.name.empty() || o.out_path.empty()) return usage("--name and --out are required");
  if (!(o.half_width >= 0.0) || o.points < 1) return usage("--half-width >= 0 and --points >= 1 are required");
  if (o.norm_name != "energy" && o.norm_name != "norm2") return usage("--norm is energy or norm2");
  if (o.model_name == "paper_arm") return run(paper_3dof_arm<double>(), o);
  if (o.model_name == "paper_arm_alternating_5pct")  // links +5%, -5%, +5% in mass and inertia
    return run(scale_link_inertia(paper_3dof_arm<double>(), {0.05, -0.05, 0.05}), o);
  if (o.model_name == "panda") return run(models::panda<double>(), o);
  if (o.model_name == "panda_alternating_10pct")  // the Gauss scenario's alternating_10pct controller model
    return run(sim::panda_alternating_model<double>(0.1), o);
  return usage(("unknown model '" + o.model_name + "'").c_str());
}
