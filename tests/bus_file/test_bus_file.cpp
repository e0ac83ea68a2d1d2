// The bus file reader (sim/bus_file.hpp): the shipped robots' files are the
// built-in joint maps and the master settings the firmware uses; defaults are
// merged; every error of docs/bus-file.md is reported with the file, the
// line, the column and the key path (one bad file each in data/); nothing
// throws; the header writer's output holds the same constants and compiles.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "osftde/hal/canopen/master.hpp"
#include "osftde/sim/bus_file.hpp"
#include "osftde/sim/robot_joint_maps.hpp"
#include "osftde/sim/virtual_can.hpp"

#include <CppUTest/TestHarness.h>

namespace {

using osftde::hal::canopen::JointChannel;
using osftde::hal::canopen::MasterConfig;
namespace sim = osftde::sim;
namespace hal = osftde::hal;

std::string data(const std::string& name) { return std::string(OSFTDE_BUS_TEST_DATA) + "/" + name; }
std::string robot_bus_file(const std::string& robot) {
  return std::string(OSFTDE_SOURCE_DIR) + "/targets/robots/" + robot + "/bus.yml";
}

int count_lines(const std::string& s) {
  if (s.empty()) return 0;
  int n = 1;
  for (char c : s) n += c == '\n';
  return n;
}

// A bad file's errors (it must not read).
std::string errors_of(const std::string& name) {
  const sim::Expected<sim::BusFile> r = sim::read_bus_file(data(name));
  CHECK_FALSE_TEXT(r.ok(), (name + " was accepted").c_str());
  return r.error;
}

// `errors` holds "FILE:LINE:COLUMN: key 'KEY': WHAT" (WHAT a prefix of the message).
void check_error(const std::string& errors, const std::string& file, int line, int column, const std::string& key,
                 const std::string& what) {
  const std::string expected =
      data(file) + ":" + std::to_string(line) + ":" + std::to_string(column) + ": key '" + key + "': " + what;
  STRCMP_CONTAINS(expected.c_str(), errors.c_str());
}

void check_channel(const JointChannel& expected, const JointChannel& got, int i) {
  const std::string at = "joint " + std::to_string(i);
  LONGS_EQUAL_TEXT(expected.bus, got.bus, at.c_str());
  LONGS_EQUAL_TEXT(expected.node, got.node, at.c_str());
  LONGS_EQUAL_TEXT(expected.sign, got.sign, at.c_str());
  CHECK_TEXT(expected.gear_ratio == got.gear_ratio, at.c_str());
  UNSIGNED_LONGS_EQUAL_TEXT(expected.counts_per_turn, got.counts_per_turn, at.c_str());
  CHECK_TEXT(expected.rated_torque == got.rated_torque, at.c_str());
  LONGS_EQUAL_TEXT(expected.max_torque_per_mille, got.max_torque_per_mille, at.c_str());
}

void check_master_config(const MasterConfig& e, const MasterConfig& g) {
  LONGS_EQUAL(e.drives, g.drives);
  for (int i = 0; i < e.drives; ++i) check_channel(e.channel[static_cast<std::size_t>(i)], g.channel[static_cast<std::size_t>(i)], i);
  LONGS_EQUAL(e.buses, g.buses);
  CHECK(e.period == g.period);
  CHECK(e.bitrate == g.bitrate);
  CHECK(e.lean_tpdo1 == g.lean_tpdo1);
  LONGS_EQUAL(e.master_node, g.master_node);
  LONGS_EQUAL(e.master_heartbeat_ms, g.master_heartbeat_ms);
  LONGS_EQUAL(e.drive_heartbeat_ms, g.drive_heartbeat_ms);
  LONGS_EQUAL(e.drive_consumer_ms, g.drive_consumer_ms);
  LONGS_EQUAL(e.rpdo_timeout_ms, g.rpdo_timeout_ms);
  CHECK(e.heartbeat_timeout == g.heartbeat_timeout);
  CHECK(e.sdo_timeout == g.sdo_timeout);
  CHECK(e.boot_timeout == g.boot_timeout);
  CHECK(e.quick_stop_option == g.quick_stop_option);
  CHECK(e.abort_connection == g.abort_connection);
}

// The configuration targets/firmware/main.cpp builds today for a robot's
// built-in map, with --realtime (lock-step then relaxes four timeouts for the
// TCG guest; the bus file describes the real bus).
MasterConfig firmware_config(const sim::RobotJointMap& map, int buses, double period) {
  MasterConfig mc;
  mc.drives = map.joints;
  for (int i = 0; i < map.joints; ++i) mc.channel[static_cast<std::size_t>(i)] = map.channel[static_cast<std::size_t>(i)];
  mc.buses = buses;
  mc.period = static_cast<hal::TimeNs>(std::llround(period * 1e9));
  mc.lean_tpdo1 = true;  // !--full-tpdo
  return mc;
}

// The master takes the configuration (joint map, 0x60C2, worst-case bus load).
void check_master_accepts(const MasterConfig& mc) {
  sim::VirtualClock clock;
  sim::VirtualCanBus bus0(clock), bus1(clock);
  hal::CanIface* ifaces[2] = {bus0.open(), bus1.open()};
  hal::canopen::CanOpenMaster master(ifaces, mc);
  STRCMP_EQUAL("", master.error_text());
  CHECK(master.error() == hal::canopen::MasterError::none);
  for (int b = 0; b < mc.buses; ++b) CHECK(master.bus_utilisation(b) > 0.0 && master.bus_utilisation(b) <= 1.0);
}

// Odd inputs, none of which may throw or read (NothingThrowsOnAnyInput).
const char* const kOddInputs[] = {
    "",
    "[1, 2]",
    "master: [",
    "\t- a",
    "{{{{",
    "*undefined",
    "&a [*a, *a]",
    "--- 1\n--- 2\n",
    "master: {sync_period: 0.001, buses: [vcan0]}\nnodes: [a, b]\n",
    "master: {sync_period: 0.001, buses: [vcan0]}\nnodes: {j: 5}\n",
    "master: {sync_period: 0.001, buses: [[x]]}\nnodes: {j: {}}\n",
    "master:\nnodes:\n",
    "? [a, b]\n: c\n",
    "master: {sync_period: 0x10, buses: [vcan0, vcan0, 0123456789abcdef]}\n",
    "nodes: {j: {node_id: 99999999999999999999999, sdo: {index: 1}, tpdo: {x: 1}, rpdo: [1]}}\n",
    "master: |\n  text\nnodes: >\n  folded\n",
};

// yaml-cpp builds its scanner's regular expressions as function-local statics
// on first use, which CppUTest's leak check would blame on whichever test
// first reads a construct: every input of this suite is read once before the
// tests (each runs in a process of its own under ctest), so a leak a test
// reports is one of the reader's.
const struct WarmUpYamlCpp {
  WarmUpYamlCpp() {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(OSFTDE_BUS_TEST_DATA, ec))
      (void)sim::read_bus_file(e.path().string());
    for (const char* robot : {"paper_3dof", "panda"}) (void)sim::read_bus_file(robot_bus_file(robot));
    for (const char* in : kOddInputs) (void)sim::read_bus_text(in, "mem.yml", ".");
    (void)sim::read_bus_text(std::string("\0\x01\xff\xfe: [\x80", 8), "bin.yml", ".");
    (void)sim::read_bus_text(std::string(200, '['), "deep.yml", ".");
  }
} warm_up_yaml_cpp;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_GROUP(BusFile){};

// ------------------------------------------------------------------ the shipped robots

TEST(BusFile, ShippedPaperArmIsTheBuiltInMap) {
  const auto f = sim::read_bus_file(robot_bus_file("paper_3dof"));
  CHECK_TEXT(f.ok(), f.error.c_str());
  const sim::RobotJointMap ref = sim::robot_joint_map(sim::Robot::paper_3dof);  // one bus: no split
  const auto map = sim::to_robot_joint_map(f.value);
  CHECK_TEXT(map.ok(), map.error.c_str());
  LONGS_EQUAL(ref.joints, map.value.joints);
  for (int i = 0; i < ref.joints; ++i)
    check_channel(ref.channel[static_cast<std::size_t>(i)], map.value.channel[static_cast<std::size_t>(i)], i);
  const auto mc = sim::to_master_config(f.value);
  CHECK_TEXT(mc.ok(), mc.error.c_str());
  check_master_config(firmware_config(ref, 1, 1e-3), mc.value);
  check_master_accepts(mc.value);
  LONGS_EQUAL(1, static_cast<long>(f.value.master.buses.size()));
  STRCMP_EQUAL("vcan0", f.value.master.buses[0].c_str());
  STRCMP_EQUAL("joint1", f.value.nodes[0].name.c_str());
  STRCMP_EQUAL("joint3", f.value.nodes[2].name.c_str());
  for (const sim::BusNode& n : f.value.nodes) {
    CHECK(std::filesystem::equivalent(n.eds_path, std::string(OSFTDE_SOURCE_DIR) + "/sim/drives/osftde_drive.eds"));
    CHECK(n.sdo.empty());
    CHECK_FALSE(n.limits.max_current.has_value());
  }
}

TEST(BusFile, ShippedPandaIsTheBuiltInMap) {
  const auto f = sim::read_bus_file(robot_bus_file("panda"));
  CHECK_TEXT(f.ok(), f.error.c_str());
  // As the firmware splits it with two --iface names: (7 + 1) / 2 = 4 joints on the first bus.
  const sim::RobotJointMap ref = sim::robot_joint_map(sim::Robot::panda, 1, 4);
  const auto map = sim::to_robot_joint_map(f.value);
  CHECK_TEXT(map.ok(), map.error.c_str());
  LONGS_EQUAL(7, map.value.joints);
  LONGS_EQUAL(2, sim::robot_bus_count(map.value));
  for (int i = 0; i < ref.joints; ++i)
    check_channel(ref.channel[static_cast<std::size_t>(i)], map.value.channel[static_cast<std::size_t>(i)], i);
  const auto mc = sim::to_master_config(f.value);
  CHECK_TEXT(mc.ok(), mc.error.c_str());
  check_master_config(firmware_config(ref, 2, 2e-3), mc.value);
  check_master_accepts(mc.value);
  STRCMP_EQUAL("vcan1", f.value.master.buses[1].c_str());
  STRCMP_EQUAL("vcan0", f.value.nodes[3].bus.c_str());
  STRCMP_EQUAL("vcan1", f.value.nodes[4].bus.c_str());
  STRCMP_EQUAL("panda_joint7", f.value.nodes[6].name.c_str());
}

// ------------------------------------------------------------------ defaults

TEST(BusFile, DefaultsAreMergedIntoEveryNode) {
  const auto f = sim::read_bus_file(data("defaults_merged.yml"));
  CHECK_TEXT(f.ok(), f.error.c_str());
  // master: only the required keys; the rest are MasterConfig's defaults.
  const MasterConfig d{};
  const auto mc = sim::to_master_config(f.value);
  CHECK_TEXT(mc.ok(), mc.error.c_str());
  LONGS_EQUAL(d.master_node, mc.value.master_node);
  CHECK(d.bitrate == mc.value.bitrate);
  LONGS_EQUAL(d.drive_consumer_ms, mc.value.drive_consumer_ms);
  LONGS_EQUAL(d.rpdo_timeout_ms, mc.value.rpdo_timeout_ms);
  CHECK(d.heartbeat_timeout == mc.value.heartbeat_timeout);
  CHECK(d.boot_timeout == mc.value.boot_timeout);
  CHECK(mc.value.lean_tpdo1);  // no node states TPDO1: the lean one
  LONGS_EQUAL(2, mc.value.buses);

  LONGS_EQUAL(2, static_cast<long>(f.value.nodes.size()));
  const sim::BusNode& shoulder = f.value.nodes[0];
  const sim::BusNode& elbow = f.value.nodes[1];
  // shoulder: everything but node_id and bus from the defaults.
  LONGS_EQUAL(0, shoulder.channel.bus);
  LONGS_EQUAL(1, shoulder.channel.node);
  LONGS_EQUAL(1, shoulder.channel.sign);
  CHECK(shoulder.channel.gear_ratio == 50.0);
  UNSIGNED_LONGS_EQUAL(4096, shoulder.channel.counts_per_turn);
  CHECK(shoulder.channel.rated_torque == 0.5);
  LONGS_EQUAL(2000, shoulder.channel.max_torque_per_mille);
  CHECK(shoulder.limits.max_current == 1500);
  CHECK(shoulder.limits.torque_slope == 10000u);
  CHECK(shoulder.limits.halt_option == 2);
  CHECK_FALSE(shoulder.limits.position_min.has_value());
  LONGS_EQUAL(1, static_cast<long>(shoulder.sdo.size()));
  LONGS_EQUAL(0x2001, shoulder.sdo[0].index);
  LONGS_EQUAL(1, shoulder.sdo[0].size);
  UNSIGNED_LONGS_EQUAL(7, shoulder.sdo[0].raw());
  // elbow: the same node id on the other bus; its own keys win, nested maps merge key by key.
  LONGS_EQUAL(1, elbow.channel.bus);
  LONGS_EQUAL(1, elbow.channel.node);
  LONGS_EQUAL(-1, elbow.channel.sign);
  CHECK(elbow.channel.gear_ratio == 120.0);
  UNSIGNED_LONGS_EQUAL(4096, elbow.channel.counts_per_turn);
  CHECK(elbow.limits.max_current == 1200);
  CHECK(elbow.limits.torque_slope == 10000u);  // from the defaults' limits
  CHECK(elbow.limits.position_min == -100000);
  CHECK(elbow.limits.position_max == 100000);
  CHECK(elbow.limits.halt_option == 2);
  // sdo: the defaults' writes first, then the node's.
  LONGS_EQUAL(2, static_cast<long>(elbow.sdo.size()));
  LONGS_EQUAL(0x2001, elbow.sdo[0].index);
  LONGS_EQUAL(0x2002, elbow.sdo[1].index);
  LONGS_EQUAL(1, elbow.sdo[1].sub_index);
  CHECK(elbow.sdo[1].is_signed);
  LONGS_EQUAL(-3, static_cast<long>(elbow.sdo[1].value));
  UNSIGNED_LONGS_EQUAL(0xFD, elbow.sdo[1].raw());
  LONGS_EQUAL(33, elbow.sdo[1].line);
}

TEST(BusFile, EveryMasterKeyReachesTheMasterConfig) {
  const auto f = sim::read_bus_file(data("master_all_keys.yml"));
  CHECK_TEXT(f.ok(), f.error.c_str());
  const auto r = sim::to_master_config(f.value);
  CHECK_TEXT(r.ok(), r.error.c_str());
  const MasterConfig& c = r.value;
  LONGS_EQUAL(1, c.drives);
  LONGS_EQUAL(1, c.buses);
  LONGS_EQUAL(100, c.master_node);
  CHECK(c.period == 2500 * hal::kNsPerUs);
  CHECK(c.bitrate == 500000.0);
  LONGS_EQUAL(20, c.master_heartbeat_ms);
  CHECK(c.heartbeat_timeout == 300 * hal::kNsPerMs);
  LONGS_EQUAL(100, c.drive_heartbeat_ms);
  LONGS_EQUAL(150, c.drive_consumer_ms);
  LONGS_EQUAL(40, c.rpdo_timeout_ms);
  CHECK(c.sdo_timeout == 500 * hal::kNsPerMs);
  CHECK(c.boot_timeout == 10 * hal::kNsPerS);
  CHECK(c.quick_stop_option == hal::cia402::QuickStopOption::quick_stop_ramp_stay);
  CHECK(c.abort_connection == hal::cia402::AbortConnectionOption::fault);
  CHECK_FALSE(c.lean_tpdo1);  // TPDO1 with torque actual
  const JointChannel& j = c.channel[0];
  LONGS_EQUAL(-1, j.sign);
  CHECK(j.gear_ratio == 160.0);
  UNSIGNED_LONGS_EQUAL(1048576, j.counts_per_turn);
  CHECK(j.rated_torque == 1.27);
  LONGS_EQUAL(2500, j.max_torque_per_mille);
  const sim::BusDriveLimits& l = f.value.nodes[0].limits;
  CHECK(l.max_current == 2000);
  CHECK(l.max_motor_speed == 6000u);
  CHECK(l.quick_stop_deceleration == 50000u);
  CHECK(l.torque_slope == 20000u);
  CHECK(l.position_min == -2000000);
  CHECK(l.position_max == 2000000);
  CHECK(l.shutdown_option == 1);
  CHECK(l.disable_operation_option == 0);
  CHECK(l.halt_option == 3);
  CHECK(l.fault_reaction_option == 4);
  // The header carries the same values.
  const std::string h = sim::bus_header(f.value, "all_keys");
  STRCMP_CONTAINS("channel(0, 1, -1, 160.0, 1048576u, 1.27, 2500),  // joint1", h.c_str());
  STRCMP_CONTAINS("  c.period = 2500000;", h.c_str());
  STRCMP_CONTAINS("  c.bitrate = 500000.0;", h.c_str());
  STRCMP_CONTAINS("  c.lean_tpdo1 = false;", h.c_str());
  STRCMP_CONTAINS("  c.master_node = 100;", h.c_str());
  STRCMP_CONTAINS("  c.master_heartbeat_ms = 20;", h.c_str());
  STRCMP_CONTAINS("  c.drive_heartbeat_ms = 100;", h.c_str());
  STRCMP_CONTAINS("  c.drive_consumer_ms = 150;", h.c_str());
  STRCMP_CONTAINS("  c.rpdo_timeout_ms = 40;", h.c_str());
  STRCMP_CONTAINS("  c.heartbeat_timeout = 300000000;", h.c_str());
  STRCMP_CONTAINS("  c.sdo_timeout = 500000000;", h.c_str());
  STRCMP_CONTAINS("  c.boot_timeout = 10000000000;", h.c_str());
  STRCMP_CONTAINS("  c.quick_stop_option = hal::cia402::QuickStopOption::quick_stop_ramp_stay;", h.c_str());
  STRCMP_CONTAINS("  c.abort_connection = hal::cia402::AbortConnectionOption::fault;", h.c_str());
}

// docs/bus-file.md's 7-joint example reads, as a package in targets/robots/<arm>/ would.
TEST(BusFile, DocumentedExampleReads) {
  const std::string doc = read_text(std::string(OSFTDE_SOURCE_DIR) + "/docs/bus-file.md");
  const std::size_t marker = doc.find("<!-- bus-file-example -->");
  CHECK_TEXT(marker != std::string::npos, "docs/bus-file.md has no example marker");
  const std::size_t start = doc.find("```yaml\n", marker);
  CHECK(start != std::string::npos);
  const std::size_t end = doc.find("\n```", start + 8);
  CHECK(end != std::string::npos);
  const std::string yaml = doc.substr(start + 8, end - start - 8 + 1);
  const auto f = sim::read_bus_text(yaml, "docs/bus-file.md example", std::string(OSFTDE_SOURCE_DIR) + "/targets/robots/arm");
  CHECK_TEXT(f.ok(), f.error.c_str());
  LONGS_EQUAL(7, static_cast<long>(f.value.nodes.size()));
  const auto mc = sim::to_master_config(f.value);
  CHECK_TEXT(mc.ok(), mc.error.c_str());
  check_master_accepts(mc.value);
  LONGS_EQUAL(2, mc.value.buses);
  CHECK(mc.value.lean_tpdo1);
  CHECK(sim::to_robot_joint_map(f.value).ok());
  const sim::BusNode& pan = f.value.nodes[0];
  STRCMP_EQUAL("shoulder_pan", pan.name.c_str());
  CHECK(pan.channel.rated_torque == 0.32);
  UNSIGNED_LONGS_EQUAL(524288, pan.channel.counts_per_turn);
  LONGS_EQUAL(1, static_cast<long>(pan.sdo.size()));
  CHECK(pan.limits.halt_option == 2);
  LONGS_EQUAL(-1, f.value.nodes[2].channel.sign);
  LONGS_EQUAL(1, f.value.nodes[4].channel.bus);
  UNSIGNED_LONGS_EQUAL(131072, f.value.nodes[4].channel.counts_per_turn);
  LONGS_EQUAL(2500, f.value.nodes[6].channel.max_torque_per_mille);
  CHECK(f.value.nodes[6].limits.max_motor_speed == 6000u);
}

// ------------------------------------------------------------------ errors, one bad file each

TEST(BusFile, UnknownKeysAtEveryLevel) {
  const std::string e = errors_of("unknown_keys.yml");
  check_error(e, "unknown_keys.yml", 2, 1, "options", "unknown key (ros2_canopen's options");
  check_error(e, "unknown_keys.yml", 6, 3, "master.baud_rate", "unknown key (did you mean 'bitrate'?");
  check_error(e, "unknown_keys.yml", 12, 5, "nodes.joint1.gear", "unknown key (did you mean 'gear_ratio'?)");
  check_error(e, "unknown_keys.yml", 18, 7, "nodes.joint1.limits.max_curent", "unknown key (did you mean 'max_current'?)");
  LONGS_EQUAL(4, count_lines(e));
}

TEST(BusFile, MissingRequiredKey) {
  const std::string e = errors_of("missing_key.yml");
  check_error(e, "missing_key.yml", 12, 3, "nodes.joint2.gear_ratio", "missing (required)");
  LONGS_EQUAL(1, count_lines(e));
}

TEST(BusFile, WrongTypes) {
  const std::string e = errors_of("wrong_types.yml");
  check_error(e, "wrong_types.yml", 3, 16, "master.sync_period", "must be a number (got 'fast')");
  check_error(e, "wrong_types.yml", 4, 10, "master.buses", "must be a list of 1..4 interface names");
  check_error(e, "wrong_types.yml", 12, 14, "nodes.joint1.node_id", "must be an integer (got the string '1')");
  check_error(e, "wrong_types.yml", 13, 22, "nodes.joint1.counts_per_turn", "must be an integer (got 1.5)");
  check_error(e, "wrong_types.yml", 14, 13, "nodes.joint1.limits", "must be a mapping (got a list)");
}

TEST(BusFile, ValuesOutOfRange) {
  const std::string e = errors_of("out_of_range.yml");
  check_error(e, "out_of_range.yml", 3, 16, "master.sync_period",
              "must be within 0.0001..0.01 s (got 1000); it is in seconds here (ros2_canopen's sync_period is in microseconds)");
  check_error(e, "out_of_range.yml", 4, 12, "master.bitrate", "must be a CiA 301 bit rate");
  STRCMP_CONTAINS("(got 500); it is in bit/s here, not kbit/s", e.c_str());
  check_error(e, "out_of_range.yml", 5, 22, "master.quick_stop_option", "must be within 0..8 (got 9)");
  check_error(e, "out_of_range.yml", 13, 21, "nodes.joint1.node_id", "must be within 1..127 (got 128)");
  check_error(e, "out_of_range.yml", 14, 36, "nodes.joint2.max_torque", "must be within 1..32767 (got 40000)");
  check_error(e, "out_of_range.yml", 14, 49, "nodes.joint2.sign", "must be 1 or -1 (got 2)");
  // In file order.
  CHECK(e.find(":14:36:") < e.find(":14:49:"));
  CHECK(e.find(":3:16:") < e.find(":13:21:"));
}

TEST(BusFile, DuplicateNodeIdOnOneBus) {
  const std::string e = errors_of("duplicate_node_id.yml");
  check_error(e, "duplicate_node_id.yml", 15, 21, "nodes.joint4.node_id",
              "node 2 on bus 'vcan0' is already joint 'joint2' (line 13)");
  LONGS_EQUAL(1, count_lines(e));  // joint3, node 2 on vcan1, is fine
}

TEST(BusFile, BusNotInMasterBuses) {
  const std::string e = errors_of("unknown_bus.yml");
  check_error(e, "unknown_bus.yml", 13, 29, "nodes.joint2.bus", "bus 'vcan2' is not in master.buses [vcan0, vcan1]");
  check_error(e, "unknown_bus.yml", 14, 3, "nodes.joint3.bus", "missing (required: master.buses names more than one bus)");
}

TEST(BusFile, MoreNodesThanTheJointMapCarries) {
  const std::string e = errors_of("too_many_nodes.yml");
  check_error(e, "too_many_nodes.yml", 24, 3, "nodes.j13",
              "13 nodes: at most 12 (sim::kMaxRobotJoints = 12, hal::canopen::kMaxDrives = 16)");
  LONGS_EQUAL(1, count_lines(e));
}

TEST(BusFile, EdsThatDoesNotExist) {
  const std::string e = errors_of("missing_eds.yml");
  check_error(e, "missing_eds.yml", 8, 10, "nodes.joint1.eds",
              "no such file '" + data("drives/no_such_drive.eds") + "' (an EDS path is relative to the bus file's folder)");
}

TEST(BusFile, UnitsTheDriveCannotGive) {
  const std::string e = errors_of("bad_units.yml");
  check_error(e, "bad_units.yml", 12, 41, "nodes.joint1.counts_per_turn", "must be >= 1 (got 0)");
  check_error(e, "bad_units.yml", 13, 38, "nodes.joint2.rated_torque", "must be > 0 (got 0)");
  check_error(e, "bad_units.yml", 16, 17, "nodes.joint3.gear_ratio", "must be > 0 (got -1)");
  check_error(e, "bad_units.yml", 17, 38, "nodes.joint4.rated_torque", "must be a finite number (got .inf)");
  check_error(e, "bad_units.yml", 18, 38, "nodes.joint5.rated_torque",
              "must be a whole number of mN m, as 0x6076 states it (got 0.1234 N m = 123.4 mN m)");
  check_error(e, "bad_units.yml", 19, 36, "nodes.joint6.gear_ratio", "must be a finite number (got .nan)");
  LONGS_EQUAL(6, count_lines(e));
}

TEST(BusFile, PdoMappingOtherThanTheMastersIsRefused) {
  const std::string e = errors_of("unsupported_pdo.yml");
  check_error(e, "unsupported_pdo.yml", 17, 11, "nodes.joint1.tpdo.1.mapping",
              "mapping not supported: this master maps TPDO1 as 0x6041:0 (statusword), 0x6064:0 (position actual)");
  STRCMP_CONTAINS("(got 0x6041:0, 0x606C:0); its PDO layout is fixed (hal/canopen/pdo.hpp)", e.c_str());
  check_error(e, "unsupported_pdo.yml", 20, 18, "nodes.joint1.tpdo.3.enabled", "TPDO3 is not supported");
  check_error(e, "unsupported_pdo.yml", 23, 23, "nodes.joint1.rpdo.1.transmission",
              "mapping not supported: this master's PDOs are synchronous, transmission type 1");
  check_error(e, "unsupported_pdo.yml", 24, 17, "nodes.joint1.rpdo.1.cob_id", "must be auto or 0x0201");
  LONGS_EQUAL(4, count_lines(e));
}

TEST(BusFile, OneTpdo1LayoutForEveryDrive) {
  const std::string e = errors_of("mixed_tpdo1.yml");
  check_error(e, "mixed_tpdo1.yml", 17, 25, "nodes.joint2.tpdo.1.mapping",
              "TPDO1 with torque actual here, but without it at 'nodes.joint1.tpdo.1.mapping' (line 14)");
}

TEST(BusFile, YamlSyntaxError) {
  const std::string e = errors_of("syntax_error.yml");
  STRCMP_CONTAINS((data("syntax_error.yml") + ":5:6: YAML: end of sequence flow not found").c_str(), e.c_str());
}

TEST(BusFile, DuplicateKeys) {
  const std::string e = errors_of("duplicate_keys.yml");
  check_error(e, "duplicate_keys.yml", 14, 5, "nodes.joint1.node_id", "duplicate key (first at line 13)");
  check_error(e, "duplicate_keys.yml", 16, 3, "nodes.joint2", "duplicate key (first at line 15)");
}

TEST(BusFile, SdoWritesThatCannotBeSent) {
  const std::string e = errors_of("bad_sdo.yml");
  check_error(e, "bad_sdo.yml", 16, 17, "nodes.joint1.sdo[0].index",
              "object 0x6072 is written by the master from max_torque");
  check_error(e, "bad_sdo.yml", 17, 46, "nodes.joint1.sdo[1].value", "must be within 0..255 (got 300)");
  check_error(e, "bad_sdo.yml", 18, 55, "nodes.joint1.sdo[2].type", "must be one of u8, i8, u16, i16, u32, i32");
  check_error(e, "bad_sdo.yml", 19, 9, "nodes.joint1.sdo[3].value", "missing (required)");
}

TEST(BusFile, BusLoadAboveTheBus) {
  const std::string e = errors_of("bus_overload.yml");
  check_error(e, "bus_overload.yml", 4, 11, "master.buses[0]", "bus 'vcan0': 7 drives need 2190 bits per cycle worst case");
}

TEST(BusFile, ErrorsInDefaultsReportedOnceWhereTheyAre) {
  const std::string e = errors_of("defaults_errors.yml");
  check_error(e, "defaults_errors.yml", 7, 3, "defaults.node_id", "node_id cannot be a default");
  check_error(e, "defaults_errors.yml", 9, 15, "defaults.gear_ratio", "must be > 0 (got -2)");
  LONGS_EQUAL(2, count_lines(e));  // three nodes take the bad gear ratio: one message
}

TEST(BusFile, HeartbeatAndDeadlineTimesThatWouldAlwaysFire) {
  const std::string e = errors_of("bad_timing.yml");
  check_error(e, "bad_timing.yml", 6, 29, "master.drive_heartbeat_consumer",
              "the drives' consumer time (drive_heartbeat_consumer 100 ms) must be longer than the firmware's heartbeat "
              "period (heartbeat_producer 100 ms)");
  check_error(e, "bad_timing.yml", 7, 22, "master.heartbeat_timeout",
              "the firmware's consumer time (heartbeat_timeout 40 ms) must be longer than the drives' heartbeat period");
  check_error(e, "bad_timing.yml", 8, 17, "master.rpdo_timeout", "must be longer than the sync period (got 5 ms)");
}

TEST(BusFile, NothingThrowsOnAnyInput) {
  for (const char* in : kOddInputs) {
    const auto r = sim::read_bus_text(in, "mem.yml", ".");
    CHECK_FALSE_TEXT(r.ok(), in);
    STRCMP_CONTAINS("mem.yml", r.error.c_str());
  }
  const std::string binary("\0\x01\xff\xfe: [\x80", 8);
  CHECK_FALSE(sim::read_bus_text(binary, "bin.yml", ".").ok());
  CHECK_FALSE(sim::read_bus_text(std::string(200, '['), "deep.yml", ".").ok());

  const auto missing = sim::read_bus_file(data("no_such_file.yml"));
  CHECK_FALSE(missing.ok());
  STRCMP_CONTAINS((data("no_such_file.yml") + ": cannot read the bus file").c_str(), missing.error.c_str());
  CHECK_FALSE(sim::read_bus_file(OSFTDE_BUS_TEST_DATA).ok());  // a directory
}

TEST(BusFile, ConversionsRefuseWhatTheyCannotCarry) {
  auto f = sim::read_bus_file(robot_bus_file("paper_3dof"));
  CHECK_TEXT(f.ok(), f.error.c_str());
  sim::BusFile big = f.value;
  while (static_cast<int>(big.nodes.size()) <= sim::kMaxRobotJoints) {
    big.nodes.push_back(big.nodes.back());
    big.nodes.back().channel.node = static_cast<std::uint8_t>(big.nodes.size());
  }
  CHECK_FALSE(sim::to_robot_joint_map(big).ok());
  CHECK(sim::to_master_config(big).ok());  // 13 drives: the master carries 16
  sim::BusFile dup = f.value;
  dup.nodes[2].channel.node = dup.nodes[0].channel.node;
  const std::string why = std::string("joint 'joint3': ") +
                          osftde::hal::canopen::to_string(osftde::hal::canopen::JointMapError::duplicate_node);
  STRCMP_CONTAINS(why.c_str(), sim::to_master_config(dup).error.c_str());
}

// ------------------------------------------------------------------ the header writer

TEST(BusFile, HeaderHoldsTheChannelsAndMasterValues) {
  const auto f = sim::read_bus_file(robot_bus_file("panda"));
  CHECK_TEXT(f.ok(), f.error.c_str());
  const std::string h = sim::bus_header(f.value, "panda_bus");
  STRCMP_CONTAINS("// Generated from bus.yml by osftde::sim::bus_header(); do not edit.", h.c_str());
  STRCMP_CONTAINS("namespace osftde::generated::panda_bus {", h.c_str());
  STRCMP_CONTAINS("inline constexpr int kDrives = 7;", h.c_str());
  STRCMP_CONTAINS("inline constexpr const char* kBusNames[kBuses] = {\"vcan0\", \"vcan1\"};", h.c_str());
  STRCMP_CONTAINS("    channel(0, 1, 1, 100.0, 131072u, 0.29, 3000),  // panda_joint1\n", h.c_str());
  STRCMP_CONTAINS("    channel(1, 5, 1, 100.0, 131072u, 0.04, 3000),  // panda_joint5\n", h.c_str());
  STRCMP_CONTAINS("  c.period = 2000000;", h.c_str());
  STRCMP_CONTAINS("  c.lean_tpdo1 = true;", h.c_str());
  STRCMP_CONTAINS("  c.heartbeat_timeout = 250000000;", h.c_str());
  STRCMP_CONTAINS("  c.quick_stop_option = hal::cia402::QuickStopOption::quick_stop_ramp;", h.c_str());
  STRCMP_CONTAINS("  c.abort_connection = hal::cia402::AbortConnectionOption::quick_stop;", h.c_str());
  STRCMP_CONTAINS("inline constexpr hal::canopen::MasterConfig kMasterConfig = master_config();", h.c_str());
  // Not an identifier: a header that does not compile, saying why.
  STRCMP_CONTAINS("#error \"bus_header: 'panda-bus' is not a C++ identifier\"", sim::bus_header(f.value, "panda-bus").c_str());
}

// The headers of both shipped files, compiled with static_asserts that their
// constants are the built-in maps and the firmware's master values.
TEST(BusFile, HeaderCompilesToTheBuiltInMaps) {
  namespace fs = std::filesystem;
  if (!fs::exists(OSFTDE_BUS_CXX)) {
    UT_PRINT("compiler " OSFTDE_BUS_CXX " not found: header compile check skipped");
    return;
  }
  const fs::path dir = fs::path(OSFTDE_BUS_OUT_DIR);
  fs::create_directories(dir);
  std::ostringstream check;
  check.precision(17);
  check << "#include \"paper_3dof_bus.hpp\"\n#include \"panda_bus.hpp\"\n";
  struct Robot {
    const char* name;
    sim::RobotJointMap map;
    int buses;
    double period;
  };
  const Robot robots[] = {{"paper_3dof", sim::robot_joint_map(sim::Robot::paper_3dof), 1, 1e-3},
                          {"panda", sim::robot_joint_map(sim::Robot::panda, 1, 4), 2, 2e-3}};
  for (const Robot& r : robots) {
    const auto f = sim::read_bus_file(robot_bus_file(r.name));
    CHECK_TEXT(f.ok(), f.error.c_str());
    const std::string ns = std::string(r.name) + "_bus";
    std::ofstream(dir / (ns + ".hpp")) << sim::bus_header(f.value, ns);
    const std::string g = "osftde::generated::" + ns + "::";
    const MasterConfig mc = firmware_config(r.map, r.buses, r.period);
    check << "static_assert(" << g << "kDrives == " << r.map.joints << " && " << g << "kBuses == " << r.buses << ");\n";
    for (int i = 0; i < r.map.joints; ++i) {
      const JointChannel& c = r.map.channel[static_cast<std::size_t>(i)];
      const std::string ch = g + "kChannels[" + std::to_string(i) + "].";
      check << "static_assert(" << ch << "bus == " << int{c.bus} << " && " << ch << "node == " << int{c.node} << " && "
            << ch << "sign == " << int{c.sign} << " && " << ch << "gear_ratio == " << c.gear_ratio << " && " << ch
            << "counts_per_turn == " << c.counts_per_turn << "u && " << ch << "rated_torque == " << c.rated_torque
            << " && " << ch << "max_torque_per_mille == " << c.max_torque_per_mille << ");\n";
      check << "static_assert(" << g << "kMasterConfig.channel[" << i << "].node == " << int{c.node} << ");\n";
    }
    const std::string m = g + "kMasterConfig.";
    check << "static_assert(" << m << "drives == " << mc.drives << " && " << m << "buses == " << mc.buses << " && " << m
          << "period == " << mc.period << " && " << m << "lean_tpdo1 && " << m << "bitrate == " << mc.bitrate << " && "
          << m << "master_node == " << int{mc.master_node} << ");\n";
    check << "static_assert(" << m << "master_heartbeat_ms == " << mc.master_heartbeat_ms << " && " << m
          << "drive_heartbeat_ms == " << mc.drive_heartbeat_ms << " && " << m << "drive_consumer_ms == "
          << mc.drive_consumer_ms << " && " << m << "rpdo_timeout_ms == " << mc.rpdo_timeout_ms << ");\n";
    check << "static_assert(" << m << "heartbeat_timeout == " << mc.heartbeat_timeout << " && " << m
          << "sdo_timeout == " << mc.sdo_timeout << " && " << m << "boot_timeout == " << mc.boot_timeout << "LL);\n";
    check << "static_assert(" << m << "quick_stop_option == osftde::hal::cia402::QuickStopOption("
          << static_cast<int>(mc.quick_stop_option) << ") && " << m
          << "abort_connection == osftde::hal::cia402::AbortConnectionOption(" << static_cast<int>(mc.abort_connection)
          << "));\n";
  }
  std::ofstream(dir / "check_bus_headers.cpp") << check.str();
  std::string cmd = std::string("\"") + OSFTDE_BUS_CXX + "\" -std=c++17 -fsyntax-only -Wall -Wextra -Wpedantic -Werror";
  std::string includes = OSFTDE_BUS_INCLUDES;
  for (std::size_t start = 0; start <= includes.size();) {
    const std::size_t bar = includes.find('|', start);
    const std::string inc = includes.substr(start, bar == std::string::npos ? std::string::npos : bar - start);
    if (!inc.empty()) cmd += " -I\"" + inc + "\"";
    if (bar == std::string::npos) break;
    start = bar + 1;
  }
  const fs::path log = dir / "check_bus_headers.log";
  cmd += " -I\"" + dir.string() + "\" \"" + (dir / "check_bus_headers.cpp").string() + "\" > \"" + log.string() + "\" 2>&1";
  const int rc = std::system(cmd.c_str());
  CHECK_TEXT(rc == 0, (cmd + "\n" + read_text(log.string())).c_str());
}
