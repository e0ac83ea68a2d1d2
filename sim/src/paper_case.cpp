// The paper's case, the parts that are not templates (paper_case.hpp);
// portable: the host's osftde_sim and the Cortex-M7 image compile it.
#include "osftde/sim/paper_case.hpp"

#include <cmath>

namespace osftde::sim {

const char* to_string(PaperController c) {
  switch (c) {
    case PaperController::pseudo_inverse: return "pseudo_inverse";
    case PaperController::osf: return "osf";
    case PaperController::osftde: return "osftde";
  }
  return "?";
}

const char* to_string(PaperModelError e) {
  switch (e) {
    case PaperModelError::none: return "none";
    case PaperModelError::inertia_5pct: return "inertia_5pct";
    case PaperModelError::params_5pct: return "params_5pct";
    case PaperModelError::payload_5pct: return "payload_5pct";
  }
  return "?";
}

void OrientationSwing::sample(double t, double& phi, double& phid, double& phidd) const {
  const double c = std::cos(omega * t), s = std::sin(omega * t);
  const double u = 0.5 * (1.0 - c);  // u' = w s / 2, u'' = w^2 c / 2
  phi = phi0 + amplitude * u * u;
  phid = amplitude * 2.0 * u * (0.5 * omega * s);
  phidd = amplitude * 2.0 * ((0.5 * omega * s) * (0.5 * omega * s) + u * (0.5 * omega * omega * c));
}

PaperCaseModels paper_case_models(PaperModelError e, double r) {
  const PaperArm exact = paper_3dof_arm<double>();
  const PaperArm alternating = scale_link_inertia(exact, {r, -r, r});
  const PaperArm heavier = scale_link_inertia(exact, {r, r, r});
  switch (e) {
    case PaperModelError::none: return {exact, exact, exact};
    case PaperModelError::inertia_5pct: return {exact, alternating, exact};
    case PaperModelError::params_5pct: return {exact, alternating, alternating};
    case PaperModelError::payload_5pct: return {heavier, exact, exact};
  }
  return {exact, exact, exact};
}

PaperGains paper_gains(const PaperScenarioOptions& o) {
  PaperGains g;
  std::get<0>(g).kp.setConstant(o.kp_position);
  std::get<0>(g).kv.setConstant(o.kv_position);
  std::get<1>(g).kp.setConstant(o.kp_orientation);
  std::get<1>(g).kv.setConstant(o.kv_orientation);
  return g;
}

PaperOsftde::Config paper_osftde_config(const PaperCaseModels& models, const NominalInertia& nominal,
                                        const PaperScenarioOptions& o) {
  PaperOsftde::Config c{models.controller_inertia, nominal.inverse, o.period, paper_gains(o),
                        Vec<double, 3>::Constant(o.torque_limit)};
  c.estimate_filter_cutoff = o.tde_filter_cutoff;
  c.correction.ideal_velocity_gain = o.tde_ideal_velocity_gain;
  c.correction.switching_gain = o.tde_switching_gain;
  c.correction.boundary_layer = o.tde_boundary_layer;
  c.schedule = nominal.schedule;
  c.schedule_recompute_estimate = o.tde_schedule_recompute;
  return c;
}

PlanarPlant<double, 3> make_paper_plant(const PaperCaseModels& models, const PaperScenarioOptions& o) {
  PlanarPlant<double, 3>::Config pc;
  pc.model = models.plant;
  pc.period = o.period;
  pc.substeps = o.substeps;
  pc.sensor = o.sensing;
  pc.friction = o.friction;
  PlanarPlant<double, 3> plant(pc);
  plant.reset(o.initial_posture);
  return plant;
}

}  // namespace osftde::sim
