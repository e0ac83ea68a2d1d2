// drive_emulator: the CiA 402 drives of a robot on SocketCAN (vcan or a real
// controller), moving the robot's plant in lock-step with the firmware's SYNC
// (sim/drive_emulator.hpp). The other side of the HIL bus.
//
//   drive_emulator --iface vcan0[,vcan1] --robot paper_3dof|panda|rotors [--drives N]
//                  [--node-base 1] [--split N] [--period 0.001] [--initial q0,q1,...]
//                  [--fault SPEC ...] [--seed N] [--max-syncs N] [--rpdo-delay 0|1] [--quiet]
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
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "osftde/hal/linux/socketcan.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/drive_emulator.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/paper_scenario.hpp"
#include "osftde/sim/robot_joint_maps.hpp"

namespace {

using namespace osftde;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Options {
  char ifaces[sim::DriveEmulator::kMaxBuses][16] = {};
  int iface_count = 0;
  sim::Robot robot = sim::Robot::paper_3dof;
  bool robot_given = false;
  int drives = 0;  // rotors
  int rpdo_delay = 0;
  int node_base = 1;
  int split = -1;
  double period = 1e-3;
  double initial_deg[sim::kMaxRobotJoints] = {};
  int initial_count = 0;
  sim::FaultSpec faults[sim::DriveEmulator::kMaxScheduledFaults];
  bool fault_has_seed[sim::DriveEmulator::kMaxScheduledFaults] = {};
  int fault_count = 0;
  std::uint32_t seed = 1;
  std::uint64_t max_syncs = 0;
  bool quiet = false;
};

void usage() {
  std::fprintf(stderr,
               "usage: drive_emulator --iface vcan0[,vcan1] --robot paper_3dof|panda|rotors [--drives N] [--node-base 1] [--split N]\n"
               "                      [--period 0.001] [--initial q0,q1,...deg] [--fault JOINT:KIND[=VALUE][@START[-END]] ...]\n"
               "                      [--seed N] [--max-syncs N] [--rpdo-delay 0|1] [--quiet]\n"
               "  fault kinds: fault[=code] silence bus-off drop=FRACTION[,SEED] delay=CYCLES bad-dlc unknown-cob\n"
               "               mode-refused (0x6060 answered, not taken: the master refuses it after NMT start)\n");
}

// Splits "a,b,c" into at most `max` numbers; false on anything else.
int parse_list(const char* s, double* out, int max) {
  int n = 0;
  while (*s != '\0') {
    char* end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || n == max) return -1;
    out[n++] = v;
    s = end;
    if (*s == ',') ++s;
    else if (*s != '\0') return -1;
  }
  return n;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (std::strcmp(a, "--quiet") == 0) {
      o.quiet = true;
      continue;
    }
    if (std::strcmp(a, "--help") == 0 || std::strcmp(a, "-h") == 0) return false;
    v = value();
    if (v == nullptr) {
      std::fprintf(stderr, "drive_emulator: %s needs a value\n", a);
      return false;
    }
    char* end = const_cast<char*>(v) + std::strlen(v);  // string options; numbers set it
    if (std::strcmp(a, "--iface") == 0) {
      o.iface_count = 0;
      const char* p = v;
      while (*p != '\0') {
        const char* comma = std::strchr(p, ',');
        const std::size_t len = comma != nullptr ? static_cast<std::size_t>(comma - p) : std::strlen(p);
        if (len == 0 || len >= sizeof o.ifaces[0] || o.iface_count == sim::DriveEmulator::kMaxBuses) {
          std::fprintf(stderr, "drive_emulator: bad --iface %s\n", v);
          return false;
        }
        std::memcpy(o.ifaces[o.iface_count], p, len);
        o.ifaces[o.iface_count++][len] = '\0';
        p += len + (comma != nullptr ? 1 : 0);
      }
    } else if (std::strcmp(a, "--robot") == 0) {
      if (!sim::parse_robot(v, o.robot)) {
        std::fprintf(stderr, "drive_emulator: unknown robot %s (paper_3dof, panda, rotors)\n", v);
        return false;
      }
      o.robot_given = true;
    } else if (std::strcmp(a, "--rpdo-delay") == 0) {
      o.rpdo_delay = static_cast<int>(std::strtol(v, &end, 10));
      if (o.rpdo_delay != 0 && o.rpdo_delay != 1) end = nullptr;
    } else if (std::strcmp(a, "--drives") == 0) {
      o.drives = static_cast<int>(std::strtol(v, &end, 10));
    } else if (std::strcmp(a, "--node-base") == 0) {
      o.node_base = static_cast<int>(std::strtol(v, &end, 10));
    } else if (std::strcmp(a, "--split") == 0) {
      o.split = static_cast<int>(std::strtol(v, &end, 10));
    } else if (std::strcmp(a, "--period") == 0) {
      o.period = std::strtod(v, &end);
    } else if (std::strcmp(a, "--initial") == 0) {
      o.initial_count = parse_list(v, o.initial_deg, sim::kMaxRobotJoints);
      if (o.initial_count < 0) end = nullptr;
    } else if (std::strcmp(a, "--fault") == 0) {
      if (o.fault_count == sim::DriveEmulator::kMaxScheduledFaults || !sim::parse_fault_spec(v, o.faults[o.fault_count])) {
        std::fprintf(stderr, "drive_emulator: bad --fault %s\n", v);
        return false;
      }
      o.fault_has_seed[o.fault_count] = std::strchr(v, ',') != nullptr;
      ++o.fault_count;
    } else if (std::strcmp(a, "--seed") == 0) {
      o.seed = static_cast<std::uint32_t>(std::strtoul(v, &end, 10));
    } else if (std::strcmp(a, "--max-syncs") == 0) {
      o.max_syncs = std::strtoull(v, &end, 10);
    } else {
      std::fprintf(stderr, "drive_emulator: unknown option %s\n", a);
      return false;
    }
    if (end == nullptr || *end != '\0') {
      std::fprintf(stderr, "drive_emulator: bad value for %s: %s\n", a, v);
      return false;
    }
  }
  if (o.iface_count == 0 || !o.robot_given) {
    std::fprintf(stderr, "drive_emulator: --iface and --robot are required\n");
    return false;
  }
  if (!(o.period > 0.0)) {
    std::fprintf(stderr, "drive_emulator: --period must be positive\n");
    return false;
  }
  if ((o.robot == sim::Robot::rotors) != (o.drives != 0) || sim::robot_dof(o.robot, o.drives) == 0) {
    std::fprintf(stderr, "drive_emulator: --drives 1..%d goes with --robot rotors (only)\n", sim::kMaxRobotJoints);
    return false;
  }
  return true;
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
  int split = o.split;
  if (o.iface_count == 2 && split < 0) split = (dof + 1) / 2;
  if (o.iface_count == 1 && split >= 0) {
    std::fprintf(stderr, "drive_emulator: --split needs two interfaces\n");
    return 2;
  }
  if (o.iface_count > 2 || (o.iface_count == 2 && (split < 1 || split >= dof))) {
    std::fprintf(stderr, "drive_emulator: with two interfaces --split must be in 1..%d\n", dof - 1);
    return 2;
  }
  const sim::RobotJointMap map = sim::robot_joint_map(o.robot, o.node_base, o.iface_count == 2 ? split : -1, o.drives);

  static hal::SocketCanIface sockets[sim::DriveEmulator::kMaxBuses];
  hal::CanIface* buses[sim::DriveEmulator::kMaxBuses] = {};
  for (int b = 0; b < o.iface_count; ++b) {
    buses[b] = open_bus(o.ifaces[b], sockets[b]);
    if (buses[b] == nullptr) return 1;
  }
  sim::DriveEmulatorOptions eo;
  eo.period = o.period;
  eo.rpdo_delay = o.rpdo_delay;
  static sim::DriveEmulator emulator;
  if (!emulator.setup(adapter, map.channel.data(), map.joints, buses, o.iface_count, eo)) {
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
                   i + 1, o.ifaces[c.bus], c.node, c.gear_ratio, c.counts_per_turn, c.rated_torque,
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
  if (!parse(argc, argv, o)) {
    usage();
    return 2;
  }
  const int dof = sim::robot_dof(o.robot, o.drives);
  if (o.initial_count != 0 && o.initial_count != dof) {
    std::fprintf(stderr, "drive_emulator: --initial needs %d angles\n", dof);
    return 2;
  }
  if (o.robot == sim::Robot::paper_3dof) {
    static sim::PlanarPlant<double, 3>::Config c;
    c.model = paper_3dof_arm<double>();
    c.period = o.period;
    c.substeps = 10;
    static sim::PlanarPlant<double, 3> plant(c);
    Vec<double, 3> q0 = sim::PaperScenarioOptions{}.initial_posture;
    for (int i = 0; i < o.initial_count; ++i) q0(i) = o.initial_deg[i] * kPi / 180.0;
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
  for (int i = 0; i < o.initial_count; ++i) q0(i) = o.initial_deg[i] * kPi / 180.0;
  plant.reset(q0);
  static sim::PlantAdapter<sim::SpatialPlant<double, 7>> adapter(plant);
  return run(adapter, o);
}
