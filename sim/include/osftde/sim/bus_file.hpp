// The bus file (host code, uses yaml-cpp; not part of the firmware): a robot's
// CANopen bus described in YAML, in the shape ros2_canopen users know
// (`master:`, `defaults:`, one entry per node under `nodes:`), read into a
// host struct and converted to the fixed-size configurations the firmware and
// the drive emulator take (hal::canopen::MasterConfig, sim::RobotJointMap),
// or written out as a header of constants for a target without a file system.
// The format, every key with its unit, default, range and CiA object:
// docs/bus-file.md.
//
// Everything is checked before anything is sent on a bus: unknown keys (at
// every level), missing required keys, wrong types, values out of range, a
// duplicate node id on one bus, a bus name not in master.buses, more nodes
// than the master (hal::canopen::kMaxDrives) and the joint map
// (sim::kMaxRobotJoints) carry, an EDS that does not exist, a unit the drive
// cannot give (counts_per_turn 0, gear_ratio <= 0, a rated torque <= 0, not
// finite or not a whole number of mN m as 0x6076 states it), a PDO mapping
// other than the one this master implements, a bus whose worst-case load at
// the sync period is above 100 %. Every error is one line
//   FILE:LINE:COLUMN: key 'nodes.joint3.gear_ratio': must be > 0 (got -1)
// (line and column 1-based, where the offending value or key is); all errors
// of a file are reported, one per line, in file order. No exception leaves
// this API: yaml-cpp's are caught and become such errors.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "osftde/hal/canopen/joint_map.hpp"
#include "osftde/hal/canopen/master.hpp"
#include "osftde/sim/robot_joint_maps.hpp"
#include "osftde/sim/expected.hpp"

namespace osftde::sim {

// The master's settings (`master:`), in the file's units. The defaults are
// hal::canopen::MasterConfig's.
struct BusMaster {
  static constexpr hal::canopen::MasterConfig kDefault{};
  std::uint8_t node_id = kDefault.master_node;       // the firmware's node id (its heartbeat COB-ID 0x700 + id)
  double sync_period = 1e-3;                         // [s], the control period and SYNC period (required)
  double bitrate = kDefault.bitrate;                 // [bit/s], every bus of the group
  std::uint16_t heartbeat_producer_ms = kDefault.master_heartbeat_ms;  // the firmware's heartbeat
  std::uint16_t heartbeat_timeout_ms =                                 // the firmware's consumer time per drive
      static_cast<std::uint16_t>(kDefault.heartbeat_timeout / hal::kNsPerMs);
  std::uint16_t drive_heartbeat_producer_ms = kDefault.drive_heartbeat_ms;  // 0x1017 on every drive
  std::uint16_t drive_heartbeat_consumer_ms = kDefault.drive_consumer_ms;   // 0x1016:1 on every drive
  std::uint16_t rpdo_timeout_ms = kDefault.rpdo_timeout_ms;                 // 0x1400:5 on every drive
  std::uint32_t sdo_timeout_ms = static_cast<std::uint32_t>(kDefault.sdo_timeout / hal::kNsPerMs);
  std::uint32_t boot_timeout_ms = static_cast<std::uint32_t>(kDefault.boot_timeout / hal::kNsPerMs);
  std::int16_t quick_stop_option = static_cast<std::int16_t>(kDefault.quick_stop_option);      // 0x605A
  std::int16_t abort_connection_option = static_cast<std::int16_t>(kDefault.abort_connection);  // 0x6007
  std::vector<std::string> buses;  // interface names (required); a node's `bus` is one of them
};

// Drive-side limits and stop behaviour (`limits:`, `option_codes:`), in the
// drive's own units, for the master to write at bring-up (it does not yet):
// absent = not in the file (the drive's value stays).
struct BusDriveLimits {
  std::optional<std::uint16_t> max_current;              // 0x6073 [per mille of rated current 0x6075]
  std::optional<std::uint32_t> max_motor_speed;          // 0x6080 [rpm, CiA 402's unit; see the drive's manual]
  std::optional<std::uint32_t> quick_stop_deceleration;  // 0x6085 [the drive's acceleration unit]
  std::optional<std::uint32_t> torque_slope;             // 0x6087 [per mille of rated torque per s]
  std::optional<std::int32_t> position_min;              // 0x607D:1 [position increments]
  std::optional<std::int32_t> position_max;              // 0x607D:2 [position increments]
  std::optional<std::int16_t> shutdown_option;           // 0x605B
  std::optional<std::int16_t> disable_operation_option;  // 0x605C
  std::optional<std::int16_t> halt_option;               // 0x605D
  std::optional<std::int16_t> fault_reaction_option;     // 0x605E
};

// One extra expedited SDO write (`sdo:` entry), in file order, defaults' first.
struct BusSdoWrite {
  std::uint16_t index = 0;
  std::uint8_t sub_index = 0;
  std::uint8_t size = 4;      // bytes: 1, 2 or 4
  bool is_signed = false;
  std::int64_t value = 0;     // as written, within the type's range
  int line = 0;               // where in the bus file (1-based)
  // The value's bits as the SDO carries them (two's complement, `size` bytes).
  std::uint32_t raw() const {
    const std::uint64_t mask = size >= 4 ? 0xFFFFFFFFull : (1ull << (8 * size)) - 1;
    return static_cast<std::uint32_t>(static_cast<std::uint64_t>(value) & mask);
  }
};

// One drive (`nodes.<joint name>`), defaults merged in.
struct BusNode {
  std::string name;                    // the joint's name: the key under `nodes:`
  std::string bus;                     // one of master.buses
  hal::canopen::JointChannel channel;  // channel.bus = index of `bus` in master.buses
  std::string eds;                     // as written
  std::string eds_path;                // resolved (relative to the bus file's folder), exists
  BusDriveLimits limits;
  std::vector<BusSdoWrite> sdo;
  int line = 0;                        // the node's key in the bus file (1-based)
};

struct BusFile {
  std::string source;            // the path it was read from (or the name given)
  BusMaster master;
  bool lean_tpdo1 = true;        // TPDO1 without torque actual (every node maps TPDO1 the same way)
  std::vector<BusNode> nodes;    // joint order = file order
  // Index of a bus name in master.buses, or -1.
  int bus_index(const std::string& name) const;
};

// Reads a bus file; errors as described above.
Expected<BusFile> read_bus_file(const std::string& path);
// The same from text: `source` names it in messages, `base_dir` is where EDS
// paths are relative to.
Expected<BusFile> read_bus_text(const std::string& text, const std::string& source, const std::string& base_dir);

// The master's configuration: channels, bus count, period, bit rate, TPDO1
// layout, node id, heartbeats, timeouts, option codes. The firmware's run mode
// may relax the timeouts afterwards (lock-step, see targets/firmware).
Expected<hal::canopen::MasterConfig> to_master_config(const BusFile& file);
// The joint map (bus, node, units) the drive emulator and the in-process
// comparison take.
Expected<RobotJointMap> to_robot_joint_map(const BusFile& file);

// A header of constants for a target without a file system: namespace
// osftde::generated::<name>, kDrives, kBuses, kJointNames, kBusNames,
// `constexpr std::array<hal::canopen::JointChannel, kDrives> kChannels` and
// `constexpr hal::canopen::MasterConfig kMasterConfig`. `name` must be a C++
// identifier (otherwise the header is an #error naming it).
std::string bus_header(const BusFile& file, const std::string& name);

}  // namespace osftde::sim
