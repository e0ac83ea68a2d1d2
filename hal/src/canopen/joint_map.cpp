#include "osftde/hal/canopen/joint_map.hpp"

#include <cmath>

#include "osftde/types.hpp"

namespace osftde::hal::canopen {

const char* to_string(JointMapError e) {
  switch (e) {
    case JointMapError::ok: return "ok";
    case JointMapError::bad_node: return "node id not in 1..127";
    case JointMapError::bad_sign: return "direction sign not +1 or -1";
    case JointMapError::bad_gear_ratio: return "gear ratio not finite and positive";
    case JointMapError::bad_encoder: return "encoder counts per turn is zero";
    case JointMapError::bad_rated_torque: return "rated torque not finite and positive";
    case JointMapError::bad_max_torque: return "max torque per mille is zero or above 32767";
    case JointMapError::duplicate_node: return "two joints on the same node of the same bus";
    case JointMapError::bad_bus: return "bus index beyond the bus group";
  }
  return "?";
}

JointMapError validate(const JointChannel& c) {
  if (c.node < 1 || c.node > 127) return JointMapError::bad_node;
  if (c.sign != 1 && c.sign != -1) return JointMapError::bad_sign;
  if (!std::isfinite(c.gear_ratio) || c.gear_ratio <= 0.0) return JointMapError::bad_gear_ratio;
  if (c.counts_per_turn == 0) return JointMapError::bad_encoder;
  if (!std::isfinite(c.rated_torque) || c.rated_torque <= 0.0) return JointMapError::bad_rated_torque;
  if (c.max_torque_per_mille == 0 || c.max_torque_per_mille > 32767) return JointMapError::bad_max_torque;
  return JointMapError::ok;
}

JointMapError validate_map(const JointChannel* ch, int n, int bus_count, int& bad) {
  for (int i = 0; i < n; ++i) {
    bad = i;
    const JointMapError e = validate(ch[i]);
    if (e != JointMapError::ok) return e;
    if (ch[i].bus >= bus_count) return JointMapError::bad_bus;
    for (int j = 0; j < i; ++j)
      if (ch[j].bus == ch[i].bus && ch[j].node == ch[i].node) return JointMapError::duplicate_node;
  }
  bad = -1;
  return JointMapError::ok;
}

double JointChannel::counts_to_rad() const {
  return 2.0 * kPi / (static_cast<double>(counts_per_turn) * gear_ratio);
}

double joint_position(const JointChannel& c, std::int32_t counts) { return c.sign * (counts * c.counts_to_rad()); }
double joint_velocity(const JointChannel& c, std::int32_t v) { return c.sign * (v * c.counts_to_rad()); }
double joint_torque(const JointChannel& c, std::int16_t pm) { return c.sign * (pm * c.joint_torque_per_mille()); }

namespace {
std::int32_t saturate_round(double x, double lo, double hi) {
  if (!std::isfinite(x)) return 0;
  const double r = std::nearbyint(x);
  return static_cast<std::int32_t>(r < lo ? lo : (r > hi ? hi : r));
}
}  // namespace

std::int32_t position_counts(const JointChannel& c, double q) {
  return saturate_round(c.sign * q / c.counts_to_rad(), -2147483648.0, 2147483647.0);
}
std::int32_t velocity_counts(const JointChannel& c, double qd) {
  return saturate_round(c.sign * qd / c.counts_to_rad(), -2147483648.0, 2147483647.0);
}
std::int16_t torque_per_mille(const JointChannel& c, double tau) {
  const double m = c.max_torque_per_mille;
  return static_cast<std::int16_t>(saturate_round(c.sign * tau / c.joint_torque_per_mille(), -m, m));
}

}  // namespace osftde::hal::canopen
