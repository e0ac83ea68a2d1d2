// The joint map at the edge: which drive on which bus moves which joint, and
// the conversions between the drive's integer units and the SI joint
// quantities core/ works in. A motor-side encoder and torque behind a gear:
//   q   = sign * counts * 2 pi / (counts_per_turn * gear_ratio)       [rad]
//   qd  = sign * counts_per_s * 2 pi / (counts_per_turn * gear_ratio) [rad/s]
//   tau = sign * per_mille / 1000 * rated_torque * gear_ratio         [N m]
// (gear efficiency is the drive's business: rated_torque is taken at the
// joint side of an ideal gear). Both the firmware and the drive emulator
// convert with these functions, so a HIL run and an in-process run with the
// same quantization see bit-identical numbers.
#pragma once

#include <cstdint>

namespace osftde::hal::canopen {

struct JointChannel {
  std::uint8_t bus = 0;              // index into the bus group
  std::uint8_t node = 0;             // CANopen node id 1..127
  std::int8_t sign = 1;              // +1 or -1: drive direction relative to the joint
  double gear_ratio = 1.0;           // motor turns per joint turn, > 0
  std::uint32_t counts_per_turn = 1u << 17;  // encoder increments per motor turn (0x608F)
  double rated_torque = 1.0;         // motor rated torque 0x6076 [N m], > 0
  std::uint16_t max_torque_per_mille = 1000;  // 0x6072, the drive's own limit

  double counts_to_rad() const;
  double joint_torque_per_mille() const { return rated_torque * gear_ratio * 1e-3; }  // N m per unit
  // The largest joint torque a target torque can carry [N m].
  double torque_limit() const { return joint_torque_per_mille() * max_torque_per_mille; }
};

enum class JointMapError : std::uint8_t {
  ok = 0, bad_node, bad_sign, bad_gear_ratio, bad_encoder, bad_rated_torque, bad_max_torque, duplicate_node, bad_bus,
};
const char* to_string(JointMapError e);
JointMapError validate(const JointChannel& c);
// Every channel valid, node ids unique per bus, buses below `bus_count`; `bad` = first offending joint.
JointMapError validate_map(const JointChannel* channels, int n, int bus_count, int& bad);

double joint_position(const JointChannel& c, std::int32_t counts);
double joint_velocity(const JointChannel& c, std::int32_t counts_per_s);
double joint_torque(const JointChannel& c, std::int16_t per_mille);
// Nearest integer, saturated to the type's range (a position beyond +/-2^31
// counts saturates instead of wrapping).
std::int32_t position_counts(const JointChannel& c, double q);
std::int32_t velocity_counts(const JointChannel& c, double qd);
// Nearest per-mille value, saturated at the drive's max torque (0x6072); a
// non-finite torque gives 0.
std::int16_t torque_per_mille(const JointChannel& c, double tau);

}  // namespace osftde::hal::canopen
