// Offline nominal-inertia tool: evaluates the TDE stability condition
// ||I - A(q)^-1 A_bar|| < 1 over a grid of postures of a robot model, chooses
// the scale s of A_bar = s A(q_center), reports the worst case and the
// admissible range of s, and writes A_bar and A_bar^-1 as a header of constexpr
// data for the firmware. Run at build time (see targets/CMakeLists.txt).
//
//   nominal_inertia_tool --model paper_arm|paper_arm_alternating_5pct
//       --center DEG,DEG,DEG --half-width DEG --points P [--norm energy|norm2]
//       --name IDENT --out FILE.hpp
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "osftde/sim/nominal_inertia_design.hpp"
#include "osftde/planar_chain.hpp"

namespace {
using namespace osftde;
using Arm = PlanarChain<double, 3>;
constexpr double kDeg = kPi / 180.0;

int usage(const char* why) {
  std::fprintf(stderr,
               "nominal_inertia_tool: %s\n"
               "usage: nominal_inertia_tool --model paper_arm|paper_arm_alternating_5pct --center D,D,D\n"
               "       --half-width DEG --points P [--norm energy|norm2] --name IDENT --out FILE.hpp\n",
               why);
  return 2;
}

bool parse_model(const std::string& name, Arm& out) {
  if (name == "paper_arm") {
    out = paper_3dof_arm<double>();
    return true;
  }
  if (name == "paper_arm_alternating_5pct") {  // links +5%, -5%, +5% in mass and inertia
    out = scale_link_inertia(paper_3dof_arm<double>(), {0.05, -0.05, 0.05});
    return true;
  }
  return false;
}

std::string matrix_literal(const Mat<double, 3, 3>& m) {
  std::ostringstream s;
  s.precision(17);
  s << "{";
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) s << (r || c ? ", " : "") << m(r, c);
  s << "}";
  return s.str();
}
}  // namespace

int main(int argc, char** argv) {
  std::string model_name, name, out_path, norm_name = "energy";
  Vec<double, 3> center = Vec<double, 3>::Zero();
  double half_width_deg = -1.0;
  int points = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    const std::string v = argv[++i];
    if (a == "--model") model_name = v;
    else if (a == "--name") name = v;
    else if (a == "--out") out_path = v;
    else if (a == "--norm") norm_name = v;
    else if (a == "--half-width") half_width_deg = std::atof(v.c_str());
    else if (a == "--points") points = std::atoi(v.c_str());
    else if (a == "--center") {
      if (std::sscanf(v.c_str(), "%lf,%lf,%lf", &center(0), &center(1), &center(2)) != 3)
        return usage("--center needs three comma-separated angles in degrees");
      center *= kDeg;
    } else {
      return usage(("unknown option " + a).c_str());
    }
  }
  Arm model;
  if (!parse_model(model_name, model)) return usage(("unknown model '" + model_name + "'").c_str());
  if (name.empty() || out_path.empty()) return usage("--name and --out are required");
  if (!(half_width_deg >= 0.0) || points < 1) return usage("--half-width >= 0 and --points >= 1 are required");
  if (norm_name != "energy" && norm_name != "norm2") return usage("--norm is energy or norm2");
  const TdeNorm norm = norm_name == "energy" ? TdeNorm::energy : TdeNorm::norm2;

  auto inertia_at = [&](const Vec<double, 3>& q) {
    PlanarKinematics<double, 3> kin;
    forward_kinematics(model, q, kin);
    return mass_matrix(model, kin);
  };
  const Vec<double, 3> hw = Vec<double, 3>::Constant(half_width_deg * kDeg);
  const PostureGrid<double, 3> grid{center - hw, center + hw, points};
  const Mat<double, 3, 3> shape = inertia_at(center);
  const NominalInertiaReport<double, 3> r = choose_nominal_inertia<double, 3>(inertia_at, grid, shape, norm);
  const double worst_energy = worst_tde_norm<double, 3>(inertia_at, grid, shape, r.scale, TdeNorm::energy);
  const double worst_norm2 = worst_tde_norm<double, 3>(inertia_at, grid, shape, r.scale, TdeNorm::norm2);

  // Largest box (same point density) around the centre where ||.||_2 < 1 at s.
  double lo = 0.0, hi = half_width_deg > 0 ? half_width_deg : 1.0;
  auto norm2_ok = [&](double w) {
    const Vec<double, 3> h = Vec<double, 3>::Constant(w * kDeg);
    return worst_tde_norm<double, 3>(inertia_at, PostureGrid<double, 3>{center - h, center + h, points}, shape,
                                     r.scale, TdeNorm::norm2) < 1.0;
  };
  while (norm2_ok(hi) && hi < 180.0) hi *= 2.0;
  for (int it = 0; it < 30; ++it) (norm2_ok(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);

  std::printf("nominal inertia '%s' for model %s, A_bar = s A(q_c), q_c = (%.1f, %.1f, %.1f) deg\n", name.c_str(),
              model_name.c_str(), center(0) / kDeg, center(1) / kDeg, center(2) / kDeg);
  std::printf("  grid: +/- %.1f deg per joint, %d points per joint (%ld postures), criterion %s\n", half_width_deg,
              points, grid.size(), norm_name.c_str());
  std::printf("  chosen s = %.4f; worst over grid: energy norm %.4f, 2-norm %.4f at q = (%.1f, %.1f, %.1f) deg\n",
              r.scale, worst_energy, worst_norm2, r.worst_posture(0) / kDeg, r.worst_posture(1) / kDeg,
              r.worst_posture(2) / kDeg);
  if (r.admissible)
    std::printf("  admissible scales (%s < 1 everywhere): %.4f < s < %.4f\n", norm_name.c_str(), r.admissible_min,
                r.admissible_max);
  else
    std::printf("  NOT admissible: no scale keeps the %s condition below 1 on this grid\n", norm_name.c_str());
  std::printf("  ||I - A^-1 A_bar||_2 < 1 holds within +/- %.1f deg of q_c at this s\n", lo);
  if (!r.admissible) {
    std::fprintf(stderr, "nominal_inertia_tool: condition violated; refusing to emit %s\n", out_path.c_str());
    return 1;
  }

  std::ofstream f(out_path);
  f.precision(17);
  f << "// Generated by targets/nominal_inertia_tool; do not edit.\n"
    << "#pragma once\n#include \"osftde/nominal_inertia_table.hpp\"\n"
    << "namespace osftde::generated {\n"
    << "inline constexpr NominalInertiaTable<3> " << name << " = {\n"
    << "    \"" << model_name << "\", \"A(q_center)\", \"" << norm_name << "\",\n"
    << "    " << r.scale << ", " << worst_energy << ", " << worst_norm2 << ", " << r.admissible_min << ", "
    << r.admissible_max << ", " << lo << ", " << half_width_deg << ", " << points << ",\n"
    << "    {" << center(0) << ", " << center(1) << ", " << center(2) << "},\n"
    << "    " << matrix_literal(r.nominal_inertia) << ",\n"
    << "    " << matrix_literal(r.nominal_inertia_inverse) << "};\n"
    << "}  // namespace osftde::generated\n";
  return f ? 0 : 1;
}
