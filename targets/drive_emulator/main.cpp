// drive_emulator: the CiA 402 drives of a robot on SocketCAN (vcan or a real
// controller), moving the robot's plant in lock-step with the firmware's SYNC
// (sim/drive_emulator.hpp). The other side of the HIL bus.
//
//   drive_emulator --iface vcan0[,vcan1] --robot paper_3dof|panda|rotors [--drives N]
//                  [--node-base 1] [--split N] [--period 0.001] [--initial q0,q1,...]
//                  [--fault SPEC ...] [--seed N] [--max-syncs N] [--rpdo-delay 0|1] [--quiet]
//   drive_emulator --bus FILE [--iface NAMES] --robot ... [the options above but --split, --node-base]
//
// --bus FILE (docs/bus-file.md): the joint map (buses, nodes, units), the
// period and the interface names from a bus file, read and checked before any
// interface is opened (an error: exit 2); --iface then renames the file's
// buses (as many names), --split and --node-base are refused, --period must be
// its sync_period, and --robot must have as many joints as it has nodes.
//
// --rpdo-delay 1: a target torque acts from the next SYNC on, one period later
// than the in-process convention, as a real drive (DriveEmulatorOptions).
//
// --robot rotors --drives N (1..12): N independent rotors (sim::RotorPlant),
// the load of the firmware's HIL timing mode.
//
// --split N: joints from index N (0-based) on the second interface (default
// with two interfaces: half, rounded up: the Panda's joints 1-4 on the first,
// 5-7 on the second). --initial in degrees (default: the scenario's posture,
// paper arm 30,60,30, Panda the figure eight's rest posture). --fault
// JOINT:KIND[=VALUE][@START[-END]] (see parse_fault_spec; --seed sets the seed
// of drop faults that name none). SIGINT / SIGTERM or --max-syncs end the run;
// the counters go to stderr.
//
// Thin: parse, wire, loop.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "bus_cli.hpp"
#include "cli.hpp"
#include "osftde/hal/linux/socketcan.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/bus_file.hpp"
#include "osftde/sim/drive_emulator.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/paper_scenario.hpp"
#include "osftde/sim/robot_joint_maps.hpp"

namespace {

using namespace osftde;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// The command line, declared in one place (declare_options); check_options
// applies the rules between options and parses the fault specs.
struct Options {
  std::string iface_list;            // --iface a[,b]
  std::vector<std::string> ifaces;   // split
  std::string robot_name;
  sim::Robot robot = sim::Robot::paper_3dof;
  int drives = 0;  // rotors
  int rpdo_delay = 0;
  int node_base = 1;
  int split = -1;
  double period = 1e-3;
  std::vector<double> initial_deg;
  std::vector<std::string> fault_specs;
  sim::FaultSpec faults[sim::DriveEmulator::kMaxScheduledFaults];
  bool fault_has_seed[sim::DriveEmulator::kMaxScheduledFaults] = {};
  int fault_count = 0;
  std::uint32_t seed = 1;
  std::uint64_t max_syncs = 0;
  bool quiet = false;
  std::string bus;                // --bus FILE
  sim::RobotJointMap bus_map{};   // from it (check_options)
  std::size_t bus_count = 0;      // its master.buses
};

void declare_options(CLI::App& app, Options& o) {
  app.add_option("--iface", o.iface_list,
                 "SocketCAN interface(s), comma-separated: one bus or two (required without --bus; with it: the "
                 "file's master.buses, renamed by as many names)");
  app.add_option("--bus", o.bus,
                 "bus file (docs/bus-file.md): joint map, period and interfaces from it, instead of --split, "
                 "--node-base, --period");
  app.add_option("--robot", o.robot_name, "the drives' robot (rotors: --drives independent rotors)")
      ->required()
      ->check(CLI::IsMember({"paper_3dof", "panda", "rotors"}));
  app.add_option("--drives", o.drives, "number of rotors (with --robot rotors, and only with it)")
      ->check(CLI::Range(1, sim::kMaxRobotJoints))
      ->default_str("");
  app.add_option("--node-base", o.node_base, "node id of joint 1 (joint i on node-base + i - 1)")
      ->check(CLI::Range(1, 127));
  app.add_option("--split", o.split,
                 "first joint (0-based) on the second interface (auto: half the joints, rounded up, on the first)")
      ->default_str("auto");
  app.add_option("--period", o.period, "SYNC period the plant advances per SYNC [s]")->check(cli::Positive);
  app.add_option("--initial", o.initial_deg,
                 "initial posture, one angle per joint [deg], comma-separated (auto: the scenario's; paper arm "
                 "30,60,30, Panda the figure eight's rest posture)")
      ->delimiter(',')
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->default_str("auto");
  app.add_option("--fault", o.fault_specs,
                 "JOINT:KIND[=VALUE][@START[-END]], repeatable; kinds: fault[=code] silence bus-off "
                 "drop=FRACTION[,SEED] delay=CYCLES bad-dlc unknown-cob mode-refused")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->allow_extra_args(false)
      ->default_str("");
  app.add_option("--seed", o.seed, "seed of the drop faults that name none (fault k: seed + k - 1)");
  app.add_option("--max-syncs", o.max_syncs, "end after this many SYNC cycles (0: at SIGINT / SIGTERM)");
  app.add_option("--rpdo-delay", o.rpdo_delay, "1: a target torque acts from the next SYNC on, as a real drive's")
      ->check(CLI::IsMember({0, 1}));
  app.add_flag("--quiet", o.quiet, "no start-up report (the counters at the end still go to stderr)");
  app.footer("mode-refused: 0x6060 answered, not taken (the master refuses it after NMT start). SIGINT / SIGTERM or "
             "--max-syncs end the run; the counters go to stderr.");
}

// --bus: the file read and checked (its errors printed as the reader words
// them, exit 2), its joint map, period and interface names taken, the options
// it decides refused.
void apply_bus_file(Options& o, const CLI::App& app) {
  const cli::LoadedBus bus = cli::load_bus_file(o.bus, app, app.count("--period") > 0 ? o.period : -1.0, false);
  const sim::BusFile& f = bus.file;
  o.bus_map = bus.map;
  o.bus_count = f.master.buses.size();
  o.period = f.master.sync_period;
  if (o.robot_name == "rotors" && o.drives == 0) o.drives = bus.map.joints;
  if (app.count("--iface") == 0) {
    o.iface_list.clear();
    for (const std::string& b : f.master.buses) o.iface_list += (o.iface_list.empty() ? "" : ",") + b;
  }
}

void check_options(Options& o, const CLI::App& app) {
  if (!o.bus.empty()) apply_bus_file(o, app);  // first: the rules below follow the file
  else if (o.iface_list.empty()) cli::usage_error("--iface", "required (or --bus FILE)");
  o.ifaces.clear();
  std::string rest = o.iface_list;
  for (std::size_t comma; ; rest.erase(0, comma + 1)) {
    comma = rest.find(',');
    const std::string name = rest.substr(0, comma);
    if (name.empty() || name.size() >= 16) cli::usage_error("--iface", "bad interface name '" + name + "'");
    o.ifaces.push_back(name);
    if (comma == std::string::npos) break;
  }
  sim::parse_robot(o.robot_name.c_str(), o.robot);
  if ((o.robot == sim::Robot::rotors) != (o.drives != 0))
    cli::usage_error("--drives", "1.." + std::to_string(sim::kMaxRobotJoints) + " goes with --robot rotors (only)");
  const int dof = sim::robot_dof(o.robot, o.drives);
  if (!o.bus.empty()) {  // the file's buses and nodes: no split
    if (o.ifaces.size() != o.bus_count)
      cli::usage_error("--iface", std::to_string(o.ifaces.size()) + " name(s), but --bus " + o.bus + " has " +
                                      std::to_string(o.bus_count) + " bus(es) in master.buses");
    if (dof != o.bus_map.joints)
      cli::usage_error(o.robot == sim::Robot::rotors ? "--drives" : "--robot",
                       o.robot_name + " has " + std::to_string(dof) + " joints, but --bus " + o.bus + " has " +
                           std::to_string(o.bus_map.joints) + " nodes");
  } else {
    if (o.ifaces.size() > 2) cli::usage_error("--iface", "one interface or two");
    if (o.ifaces.size() == 1 && o.split >= 0) cli::usage_error("--split", "needs two interfaces");
    const int split = o.split >= 0 ? o.split : (dof + 1) / 2;  // two interfaces
    if (o.ifaces.size() == 2 && dof < 2) cli::usage_error("--iface", "two interfaces need two joints or more");
    if (o.ifaces.size() == 2 && (split < 1 || split >= dof))
      cli::usage_error("--split", "with two interfaces in 1.." + std::to_string(dof - 1));
  }
  if (!o.initial_deg.empty() && static_cast<int>(o.initial_deg.size()) != dof)
    cli::usage_error("--initial", "needs " + std::to_string(dof) + " angles");
  if (o.fault_specs.size() > static_cast<std::size_t>(sim::DriveEmulator::kMaxScheduledFaults))
    cli::usage_error("--fault", "at most " + std::to_string(sim::DriveEmulator::kMaxScheduledFaults) + " faults");
  o.fault_count = 0;
  for (const std::string& spec : o.fault_specs) {
    if (!sim::parse_fault_spec(spec.c_str(), o.faults[o.fault_count]))
      cli::usage_error("--fault", "bad spec '" + spec + "'");
    o.fault_has_seed[o.fault_count++] = spec.find(',') != std::string::npos;
  }
}

// The one place that knows the interfaces are SocketCAN.
hal::CanIface* open_bus(const char* ifname, hal::SocketCanIface& socket) {
  if (!socket.open(ifname)) {
    std::fprintf(stderr, "drive_emulator: %s\n", socket.error_text());  // names the interface, errno and a hint
    return nullptr;
  }
  return &socket;
}

void print_summary(const sim::DriveEmulator& e) {
  const sim::EmulatorCounters c = e.counters();
  std::fprintf(stderr,
               "drive_emulator: plant time %.6f s; syncs %llu, cycles %llu (incomplete %llu), plant steps %llu\n"
               "  rx: nmt %llu, sdo %llu, rpdo %llu, heartbeat %llu, unknown %llu, errors %llu, rpdo length errors %llu\n"
               "  tx: tpdo %llu, sdo %llu, heartbeat %llu, emcy %llu, malformed %llu, suppressed %llu, dropped %llu, failed %llu\n"
               "  sdo aborts %llu, faults injected %llu, heartbeat timeouts %llu, rpdo timeouts %llu, quick stops %llu, faults %llu\n",
               e.plant().time(), static_cast<unsigned long long>(c.syncs), static_cast<unsigned long long>(c.cycles),
               static_cast<unsigned long long>(c.incomplete_cycles), static_cast<unsigned long long>(c.plant_steps),
               static_cast<unsigned long long>(c.rx_nmt), static_cast<unsigned long long>(c.rx_sdo),
               static_cast<unsigned long long>(c.rx_rpdo), static_cast<unsigned long long>(c.rx_heartbeat),
               static_cast<unsigned long long>(c.rx_unknown), static_cast<unsigned long long>(c.rx_errors),
               static_cast<unsigned long long>(c.rpdo_length_errors), static_cast<unsigned long long>(c.tx_tpdo),
               static_cast<unsigned long long>(c.tx_sdo), static_cast<unsigned long long>(c.tx_heartbeat),
               static_cast<unsigned long long>(c.tx_emcy), static_cast<unsigned long long>(c.tx_malformed),
               static_cast<unsigned long long>(c.tx_suppressed), static_cast<unsigned long long>(c.tx_dropped),
               static_cast<unsigned long long>(c.tx_failed), static_cast<unsigned long long>(c.sdo_aborts),
               static_cast<unsigned long long>(c.faults_injected), static_cast<unsigned long long>(c.heartbeat_timeouts),
               static_cast<unsigned long long>(c.rpdo_timeouts), static_cast<unsigned long long>(c.quick_stops),
               static_cast<unsigned long long>(c.faults));
  for (int i = 0; i < e.joints(); ++i) {
    const sim::EmulatedDrive& d = e.drive(i);
    std::fprintf(stderr, "  joint %d: bus %d node %d nmt %s state %s\n", i + 1, d.channel().bus, d.node(),
                 hal::canopen::to_string(d.nmt_state()), hal::cia402::to_string(d.state()));
  }
}

int run(sim::EmulatedPlant& adapter, const Options& o) {
  const int dof = adapter.dof();
  const int iface_count = static_cast<int>(o.ifaces.size());
  const int split = iface_count == 2 ? (o.split >= 0 ? o.split : (dof + 1) / 2) : -1;  // check_options
  const sim::RobotJointMap map = o.bus.empty() ? sim::robot_joint_map(o.robot, o.node_base, split, o.drives) : o.bus_map;

  static hal::SocketCanIface sockets[sim::DriveEmulator::kMaxBuses];
  hal::CanIface* buses[sim::DriveEmulator::kMaxBuses] = {};
  for (int b = 0; b < iface_count; ++b) {
    buses[b] = open_bus(o.ifaces[static_cast<std::size_t>(b)].c_str(), sockets[b]);
    if (buses[b] == nullptr) return 1;
  }
  sim::DriveEmulatorOptions eo;
  eo.period = o.period;
  eo.rpdo_delay = o.rpdo_delay;
  static sim::DriveEmulator emulator;
  if (!emulator.setup(adapter, map.channel.data(), map.joints, buses, iface_count, eo)) {
    std::fprintf(stderr, "drive_emulator: %s\n", emulator.error());
    return 2;
  }
  for (int f = 0; f < o.fault_count; ++f) {
    sim::FaultSpec spec = o.faults[f];
    if (!o.fault_has_seed[f]) spec.seed = o.seed + static_cast<std::uint32_t>(f);
    if (!emulator.schedule_fault(spec)) {
      std::fprintf(stderr, "drive_emulator: fault %d names joint %d of %d\n", f + 1, spec.joint + 1, dof);
      return 2;
    }
  }
  if (!o.quiet) {
    std::fprintf(stderr, "drive_emulator: %s, %d joints, period %.6f s, lock-step on SYNC\n", sim::to_string(o.robot),
                 dof, o.period);
    for (int i = 0; i < dof; ++i) {
      const auto& c = map.channel[static_cast<std::size_t>(i)];
      std::fprintf(stderr, "  joint %d: %s node %d, gear %.0f, %u counts/turn, rated %.3f N m, max %u per mille (%.2f N m)\n",
                   i + 1, o.ifaces[c.bus].c_str(), c.node, c.gear_ratio, c.counts_per_turn, c.rated_torque,
                   c.max_torque_per_mille, c.torque_limit());
    }
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  emulator.power_on();
  while (g_stop == 0 && (o.max_syncs == 0 || emulator.cycles() < o.max_syncs)) {
    // Short slices, so a signal or --max-syncs ends the run within 20 ms.
    if (!emulator.service(emulator.now() + 20 * hal::kNsPerMs)) {
      const timespec pause{0, 1000000};  // an interface that fails at once: do not spin
      nanosleep(&pause, nullptr);
    }
  }
  print_summary(emulator);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"drive_emulator: the CiA 402 drives of a robot on SocketCAN, moving its plant in lock-step with the "
               "firmware's SYNC (the other side of the HIL bus)",
               "drive_emulator"};
  cli::conventions(app);
  declare_options(app, o);
  if (const int rc = cli::parse(app, argc, argv, [&] { check_options(o, app); }); rc >= 0) return rc;
  const int dof = sim::robot_dof(o.robot, o.drives);
  const int initial_count = static_cast<int>(o.initial_deg.size());
  if (o.robot == sim::Robot::paper_3dof) {
    static sim::PlanarPlant<double, 3>::Config c;
    c.model = paper_3dof_arm<double>();
    c.period = o.period;
    c.substeps = 10;
    static sim::PlanarPlant<double, 3> plant(c);
    Vec<double, 3> q0 = sim::PaperScenarioOptions{}.initial_posture;
    for (int i = 0; i < initial_count; ++i) q0(i) = o.initial_deg[static_cast<std::size_t>(i)] * kPi / 180.0;
    plant.reset(q0);
    static sim::PlantAdapter<sim::PlanarPlant<double, 3>> adapter(plant);
    return run(adapter, o);
  }
  if (o.robot == sim::Robot::rotors) {
    static sim::RotorPlant rotors(dof, o.period);
    return run(rotors, o);
  }
  static sim::SpatialPlant<double, 7>::Config c;
  c.model = models::panda<double>();
  c.period = o.period;
  c.substeps = 10;
  static sim::SpatialPlant<double, 7> plant(c);
  Vec<double, 7> q0 = sim::GaussScenarioOptions{}.rest_posture;
  for (int i = 0; i < initial_count; ++i) q0(i) = o.initial_deg[static_cast<std::size_t>(i)] * kPi / 180.0;
  plant.reset(q0);
  static sim::PlantAdapter<sim::SpatialPlant<double, 7>> adapter(plant);
  return run(adapter, o);
}
