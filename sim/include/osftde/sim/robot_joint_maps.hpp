// The default joint map of each robot: which drive (bus, node) moves which
// joint, and the drive's units (sign, gear, encoder, rated and max torque).
// One place, included by the drive emulator and by the firmware, so both
// sides of a HIL run convert with the same numbers (hal/canopen/joint_map.hpp
// does the converting).
//
// Every drive here has a gear of 100 and a 2^17-count motor encoder: a joint
// resolution of 2 pi / (2^17 * 100) = 4.8e-7 rad (0.1 arc-second), below any
// error the papers report. The torque unit is one per mille of the motor's
// rated torque reflected through the gear, so the rated torque sets the torque
// resolution and 0x6072 (max torque, per mille) the joint's torque limit.
//
// Paper 3-DOF arm. Its scenario (README, results/paper_table1) needs at most
// 10.33 N m on joint 1 (payload_5pct), 1.46 N m on joint 2 and 1.58 N m on
// joint 3; holding the arm stretched horizontally needs 22.1 / 9.8 / 2.5 N m.
// Each limit is the larger of twice the scenario's peak and 1.25x the worst
// static gravity torque (sized for the scenario alone, 3.2 N m on joint 2, the
// arm could not hold itself, nor be stopped by its brakes, away from the
// scenario's postures), the peak a servo's usual 2-3x its rated torque:
//   joint 1: rated 0.1 N m motor x 100 = 10 N m per 1000 per mille, 0.01 N m
//            resolution, max 3000 per mille = 30 N m;
//   joint 2: rated 0.05 N m x 100 = 5 N m per 1000, 0.005 N m resolution,
//            max 2500 per mille = 12.5 N m;
//   joint 3: rated 0.02 N m x 100 = 2 N m per 1000, 0.002 N m resolution,
//            max 2000 per mille = 4 N m.
// (A 0.5 N m motor everywhere, 0.05 N m per unit, would quantise joint 3's
// 1.5 N m to 3 %.)
//
// Franka Panda: the published joint torque limits, 87 N m (joints 1-4) and
// 12 N m (joints 5-7), as 3x the rated torque (a servo motor's usual peak to
// continuous ratio): rated joint torque 29 N m (motor 0.29 N m, 0.029 N m per
// unit) and 4 N m (motor 0.04 N m, 0.004 N m per unit), max 3000 per mille.
// The figure-eight scenario peaks at 19.6 N m (joint 4) and 1.8 N m (joint 6).
//
// Rotors: N independent joints (1..12), each a drive on a 1:100 gear moving a
// rotor of 0.01 kg m^2 (sim::RotorPlant), rated 0.1 N m at the motor (10 N m
// at the joint), max 3000 per mille. No robot: the load of the HIL timing mode
// (firmware --timing), where only the number of drives matters.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>

#include "osftde/hal/canopen/joint_map.hpp"

namespace osftde::sim {

enum class Robot : std::uint8_t { paper_3dof, panda, rotors };

inline const char* to_string(Robot r) {
  return r == Robot::paper_3dof ? "paper_3dof" : r == Robot::panda ? "panda" : "rotors";
}
inline bool parse_robot(const char* s, Robot& out) {
  if (std::strcmp(s, "rotors") == 0) {
    out = Robot::rotors;
    return true;
  }
  if (std::strcmp(s, "paper_3dof") == 0) {
    out = Robot::paper_3dof;
    return true;
  }
  if (std::strcmp(s, "panda") == 0) {
    out = Robot::panda;
    return true;
  }
  return false;
}

constexpr int kMaxRobotJoints = 12;

struct RobotJointMap {
  int joints = 0;
  std::array<hal::canopen::JointChannel, kMaxRobotJoints> channel{};
};

// Joints of a robot; rotors: `rotors` of them (1..kMaxRobotJoints, else 0).
constexpr int robot_dof(Robot r, int rotors = 0) {
  return r == Robot::paper_3dof ? 3 : r == Robot::panda ? 7 : (rotors >= 1 && rotors <= kMaxRobotJoints ? rotors : 0);
}

// The robot's joint map with joint i on node `node_base + i`; joints from index
// `split` on (0-based; split >= dof or < 0: none) on bus 1, the others on bus 0.
inline RobotJointMap robot_joint_map(Robot r, int node_base = 1, int split = -1, int rotors = 0) {
  RobotJointMap m;
  m.joints = robot_dof(r, rotors);
  for (int i = 0; i < m.joints; ++i) {
    hal::canopen::JointChannel& c = m.channel[static_cast<std::size_t>(i)];
    c.bus = static_cast<std::uint8_t>(split >= 0 && i >= split ? 1 : 0);
    c.node = static_cast<std::uint8_t>(node_base + i);
    c.sign = 1;
    c.gear_ratio = 100.0;
    c.counts_per_turn = 1u << 17;
    if (r == Robot::paper_3dof) {
      constexpr double rated[3] = {0.1, 0.05, 0.02};
      constexpr std::uint16_t max[3] = {3000, 2500, 2000};
      c.rated_torque = rated[i];
      c.max_torque_per_mille = max[i];
    } else if (r == Robot::rotors) {
      c.rated_torque = 0.1;
      c.max_torque_per_mille = 3000;
    } else {
      c.rated_torque = i < 4 ? 0.29 : 0.04;
      c.max_torque_per_mille = 3000;
    }
  }
  return m;
}

// How many buses a map uses (highest bus index + 1).
inline int robot_bus_count(const RobotJointMap& m) {
  int n = 0;
  for (int i = 0; i < m.joints; ++i) n = m.channel[static_cast<std::size_t>(i)].bus + 1 > n ? m.channel[static_cast<std::size_t>(i)].bus + 1 : n;
  return n;
}

}  // namespace osftde::sim
