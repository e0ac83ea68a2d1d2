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
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "osftde/controller_common.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/nominal_inertia_design.hpp"
#include "osftde/sim/panda_model_error.hpp"
#include "osftde/spatial_chain.hpp"

namespace {
using namespace osftde;
constexpr double kDeg = kPi / 180.0;

// The command line, declared in one place (declare_options); check_options
// converts the degrees and checks what depends on the model.
struct Options {
  std::string model_name, name, out_path, norm_name = "energy";
  std::vector<double> center;  // [rad]
  double half_width = -1.0;      // [rad]
  double half_width_deg = -1.0;  // the same in degrees, as given (or converted once)
  int points = 0;
  bool norm2_box = true;       // search the largest box where ||.||_2 < 1 (3^7 SVDs per probe on the Panda)
  // The schedule (empty: one constant A_bar).
  std::vector<int> schedule_joints, schedule_cells;     // joints 0-based (1-based on the command line)
  std::vector<double> schedule_lower, schedule_width;  // [rad]
  double hysteresis = 0.0;  // [rad]
  // A cell is admissible when its worst case stays below this bound (1: the
  // stability condition itself). In the energy norm some scale always
  // satisfies the condition (s -> 0 gives a norm just under 1, an estimate
  // that contracts too slowly to track), so a table asks for a margin.
  double schedule_max_norm = 1.0;
  int other_points = 0;  // grid points of the unscheduled joints per cell (0: --points)
};

int model_dof(const std::string& model) { return model.rfind("panda", 0) == 0 ? 7 : 3; }

// As given on the command line, before check_options converts them.
struct Given {
  std::vector<double> center_deg, center_rad, lower_deg, width_deg;
  CLI::Option *center = nullptr, *center_rad_opt = nullptr, *half_width = nullptr, *half_width_rad = nullptr;
  double hysteresis_deg = 0.0;
};

void declare_options(CLI::App& app, Options& o, Given& g) {
  using cli::NonNegative;
  app.add_option("--model", o.model_name, "the robot model A(q) comes from")
      ->required()
      ->check(CLI::IsMember({"paper_arm", "paper_arm_alternating_5pct", "panda", "panda_alternating_10pct"}));
  g.center = app.add_option("--center", g.center_deg, "grid centre q_c, one angle per joint [deg], comma-separated")
                 ->delimiter(',')
                 ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
                 ->default_str("");
  g.center_rad_opt = app.add_option("--center-rad", g.center_rad, "grid centre q_c [rad] (instead of --center)")
                         ->delimiter(',')
                         ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
                         ->default_str("")
                         ->excludes(g.center);
  g.half_width = app.add_option_function<double>(
                        "--half-width",
                        [&o](double deg) {
                          o.half_width_deg = deg;
                          o.half_width = deg * kDeg;
                        },
                        "grid half width per joint [deg]")
                     ->check(NonNegative);
  g.half_width_rad = app.add_option_function<double>(
                            "--half-width-rad",
                            [&o](double rad) {
                              o.half_width = rad;
                              o.half_width_deg = rad / kDeg;
                            },
                            "grid half width per joint [rad] (instead of --half-width)")
                         ->check(NonNegative)
                         ->excludes(g.half_width);
  app.add_option("--points", o.points, "grid points per joint")->required()->check(cli::at_least(1))->default_str("");
  app.add_option("--norm", o.norm_name, "the criterion ||I - A^-1 A_bar||")->check(CLI::IsMember({"energy", "norm2"}));
  app.add_option_function<std::string>(
         "--norm2-box", [&o](const std::string& v) { o.norm2_box = v == "on"; },
         "search the largest box around q_c where the 2-norm < 1 (default: on)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--name", o.name, "the table's identifier in the header")->required();
  app.add_option("--out", o.out_path, "the header to write")->required();
  // The configuration-scheduled A_bar.
  app.add_option("--schedule-joints", o.schedule_joints, "scheduled joints, 1-based, comma-separated (1..3 of them)")
      ->delimiter(',')
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->default_str("");
  app.add_option("--schedule-lower-deg", g.lower_deg, "lower edge of the cells per scheduled joint [deg]")
      ->delimiter(',')
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->default_str("");
  app.add_option("--schedule-width-deg", g.width_deg, "cell width per scheduled joint [deg]")
      ->delimiter(',')
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->default_str("");
  app.add_option("--schedule-cells", o.schedule_cells, "cells per scheduled joint")
      ->delimiter(',')
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->default_str("");
  app.add_option("--hysteresis-deg", g.hysteresis_deg, "switching hysteresis between cells [deg]")->check(NonNegative);
  app.add_option("--schedule-max-norm", o.schedule_max_norm, "a cell is admissible when its worst case is below this")
      ->check(cli::Positive);
  app.add_option("--other-points", o.other_points, "grid points per unscheduled joint in a cell (0: --points)")
      ->check(NonNegative);
}

// After parsing: degrees to radians, and what depends on the model.
void check_options(Options& o, const Given& g) {
  const int n = model_dof(o.model_name);
  if (g.center->count() == 0 && g.center_rad_opt->count() == 0)
    cli::usage_error("--center", "--center or --center-rad is required");
  o.center.clear();
  for (double d : g.center_deg) o.center.push_back(d * kDeg);
  for (double r : g.center_rad) o.center.push_back(r);
  if (static_cast<int>(o.center.size()) != n)
    cli::usage_error(g.center->count() ? "--center" : "--center-rad",
                     "needs " + std::to_string(n) + " comma-separated angles for model " + o.model_name);
  if (g.half_width->count() == 0 && g.half_width_rad->count() == 0)
    cli::usage_error("--half-width", "--half-width or --half-width-rad is required");
  for (double d : g.lower_deg) o.schedule_lower.push_back(d * kDeg);
  for (double d : g.width_deg) o.schedule_width.push_back(d * kDeg);
  o.hysteresis = g.hysteresis_deg * kDeg;
  const std::size_t dims = o.schedule_joints.size();
  if (dims == 0 && (!o.schedule_lower.empty() || !o.schedule_width.empty() || !o.schedule_cells.empty()))
    cli::usage_error("--schedule-joints", "the --schedule-* options need the scheduled joints");
  if (dims == 0) return;
  if (dims > static_cast<std::size_t>(kMaxScheduledJoints) || o.schedule_lower.size() != dims ||
      o.schedule_width.size() != dims || o.schedule_cells.size() != dims)
    cli::usage_error("--schedule-joints",
                     "--schedule-joints, -lower-deg, -width-deg and -cells need one entry per scheduled joint (1..3)");
  for (std::size_t d = 0; d < dims; ++d) {
    if (o.schedule_joints[d] < 1 || o.schedule_joints[d] > n)
      cli::usage_error("--schedule-joints", "joint " + std::to_string(o.schedule_joints[d]) + " is not in 1.." +
                                                std::to_string(n));
    if (o.schedule_cells[d] < 1) cli::usage_error("--schedule-cells", "fewer than one cell");
    if (!(o.schedule_width[d] > 2.0 * o.hysteresis))
      cli::usage_error("--schedule-width-deg", "a cell not wider than twice the hysteresis");
    --o.schedule_joints[d];  // 0-based from here on
  }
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
  const int dims = static_cast<int>(o.schedule_joints.size());  // 1..kMaxScheduledJoints (check_options)
  NominalInertiaSchedule<N> s{};
  s.dims = dims;
  s.hysteresis = o.hysteresis;
  s.cell_count = 1;
  for (int d = 0; d < dims; ++d) {
    s.joint[d] = static_cast<int>(o.schedule_joints[d]);
    s.lower[d] = o.schedule_lower[d];
    s.cell_width[d] = o.schedule_width[d];
    s.cells[d] = static_cast<int>(o.schedule_cells[d]);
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
  Vec<double, N> center;  // N angles (check_options)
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
  Given given;
  CLI::App app{"nominal_inertia_tool: chooses A_bar = s A(q_c) by the TDE stability condition ||I - A(q)^-1 A_bar|| < 1 "
               "over a grid of postures and writes it as a header (with --schedule-*: a configuration-scheduled table)",
               "nominal_inertia_tool"};
  cli::conventions(app);
  declare_options(app, o, given);
  if (const int rc = cli::parse(app, argc, argv, [&] { check_options(o, given); }); rc >= 0) return rc;
  if (o.model_name == "paper_arm") return run(paper_3dof_arm<double>(), o);
  if (o.model_name == "paper_arm_alternating_5pct")  // links +5%, -5%, +5% in mass and inertia
    return run(scale_link_inertia(paper_3dof_arm<double>(), {0.05, -0.05, 0.05}), o);
  if (o.model_name == "panda") return run(models::panda<double>(), o);
  return run(sim::panda_alternating_model<double>(0.1), o);  // panda_alternating_10pct: the Gauss scenario's model
}
