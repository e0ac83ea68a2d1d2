// Host HIL firmware: OSFTDE driving CiA 402 drives over SocketCAN (CANopen,
// cyclic synchronous torque), through the same static loop and control task
// as the in-process runs. Two scenarios: the OSFTDE paper's 3-DOF experiment
// (--robot paper_3dof --scenario paper) and the Gauss paper's figure eight on
// the Panda (--robot panda --scenario figure_eight; seven drives, with two
// --iface names joints 1-4 on the first bus and 5-7 on the second).
//
//   firmware --iface vcan0[,vcan1] [--robot paper_3dof|panda] [--split K] [--node-base 1]
//            [--scenario paper|figure_eight] [--controller osftde] [--model-error E]
//            [--period S] [--duration S] [--settle S] [--cycle-time S] [--end-time S]
//            [--out DIR] [--realtime] [--full-tpdo] [--collect-timeout-ms MS] [--stop-timeout-ms MS]
//            [--compare-inprocess [--tolerance T]] [--watchdog-ms MS] [--stall-on-sigusr2 MS]
//
// paper: E = none|inertia_5pct|params_5pct|payload_5pct, --duration and
// --settle of the swing, period 1 ms. figure_eight: E = none|alternating_10pct,
// --cycle-time 8 or 4 s per figure eight, --end-time ends the run early (0:
// settle + ramp + two scored cycles), A_bar the generated header's (the same as
// host_sim's: the grid is cmake/panda_nominal_inertia.cmake's), period 2 ms
// by default: the Panda's four drives on the first bus need 1275 bits per
// cycle (lean TPDO1), more than a 1 Mbit/s bus carries in 1 ms, and the
// master refuses that (README, bus load).
//
// Brings the drives up (NMT, SDO configuration, PDO mapping, CiA 402 enable),
// runs the scenario, quick-stops the drives, puts them back to
// pre-operational and exits; SIGINT/SIGTERM end the run the same way. By
// default the loop runs in lock-step with the bus (the drive emulator
// advances its plant one period per SYNC, so results do not depend on the
// host's speed); --realtime paces the SYNC on the wall clock instead.
// --compare-inprocess also runs the same case over the in-process plant seen
// through the same joint map and exits non-zero when a measured position
// differs by more than --tolerance (default 0: the two must be identical);
// --drive-delay 1 when the drives actuate a torque at the next SYNC
// (drive_emulator --rpdo-delay 1, as real CiA 402 drives): the control task
// then books each torque as acting one cycle later (the time-delay estimate's
// timing contract), and the in-process run holds each torque back one cycle too.
//
// Writes DIR/hil_<controller>_<model error>.csv (the scenario's columns,
// measured; figure_eight: hil_<robot>_figure_eight_<controller>_<error>.csv)
// and DIR/hil_summary.json.
//
// The control task's monitor (hal/linux/monitor_thread.hpp): a thread of its
// own watches the control task's kicks on the monotonic clock (every 1/20 of
// the timeout, at least 1 ms); when none
// comes for --watchdog-ms (default: lock-step 500 ms + the collect timeout, the
// longest a healthy lock-step cycle waits; real time 20 periods; 0: off) it
// latches the stop and sends NMT enter pre-operational to every node on every
// bus through CAN sockets of its own: the drives leave operational, react as
// to a lost connection (0x6007, as the firmware configures it: quick stop) and act on no RPDO from then
// on, so whatever the control thread writes when it wakes is not acted on.
// The control task, when it wakes, obeys the latch (reason watchdog, fault,
// zero torque) and the firmware exits 3. --stall-on-sigusr2 MS: on SIGUSR2
// the control thread sleeps MS ms after its current cycle (a test hook for the
// HIL check firmware_stall).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "osftde/hal/canopen/master.hpp"
#include "osftde/hal/canopen/protocol.hpp"
#include "osftde/hal/linux/monitor_thread.hpp"
#include "osftde/hal/linux/realtime.hpp"
#include "osftde/hal/linux/socketcan.hpp"
#include "osftde/sim/gauss_nominal_inertia.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/paper_report.hpp"
#include "osftde/sim/paper_scenario.hpp"
#include "osftde/sim/robot_joint_maps.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct.hpp"
#include "timing.hpp"

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_stall_ms{0};  // --stall-on-sigusr2: what SIGUSR2 asks of the control thread
int g_stall_on_sigusr2 = 0;

struct Options {
  std::string ifaces = "vcan0";
  std::string robot = "paper_3dof", scenario = "paper", controller = "osftde", model_error = "none";
  int split = -1, node_base = 1;
  double duration = 4.0, settle = 1.0, period = -1.0, cycle_time = 4.0, end_time = 0.0;
  bool timing = false;  // --timing: the HIL timing mode (timing.hpp) with --drives rotors
  bool timing_step = true;  // --no-step: the exchange alone, without the shipped control step
  int drives = 0, cycles = 1000;
  int drive_delay = 0;  // --drive-delay 1: the drives actuate at the next SYNC (the estimate and the comparison know)
  std::string environment = "native";
  std::string out = "results/hil";
  bool realtime = false, full_tpdo = false, compare = false;
  double collect_timeout_ms = -1.0, stop_timeout_ms = 2000.0, tolerance = 0.0;
  double watchdog_ms = -1.0;  // the monitor's timeout; -1: the default (see the header), 0: no monitor
  int stall_on_sigusr2 = 0;   // ms
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "firmware: %s\nusage: firmware --iface vcan0[,vcan1] [--robot paper_3dof|panda] [--split K] [--node-base 1]\n"
               "  [--scenario paper|figure_eight] [--controller osftde] [--model-error E] [--period S]\n"
               "  paper: [--duration S] [--settle S], E = none|inertia_5pct|params_5pct|payload_5pct\n"
               "  figure_eight: [--cycle-time S] [--end-time S], E = none|alternating_10pct\n"
               "  [--out DIR] [--realtime] [--full-tpdo] [--collect-timeout-ms MS]\n"
               "  [--stop-timeout-ms MS] [--compare-inprocess [--tolerance T] [--drive-delay 0|1]]\n"
               "  [--watchdog-ms MS] [--stall-on-sigusr2 MS]\n"
               "  timing mode: firmware --timing --iface vcan0[,vcan1] --drives N [--period S] [--cycles K]\n"
               "               [--environment TEXT] [--out DIR] [--no-step]   (drive_emulator --robot rotors --drives N;\n"
               "               with 3 or 7 drives the shipped OSFTDE step runs in each cycle unless --no-step)\n",
               why);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--iface") o.ifaces = next();
    else if (a == "--robot") o.robot = next();
    else if (a == "--scenario") o.scenario = next();
    else if (a == "--controller") o.controller = next();
    else if (a == "--model-error") o.model_error = next();
    else if (a == "--split") o.split = std::atoi(next().c_str());
    else if (a == "--node-base") o.node_base = std::atoi(next().c_str());
    else if (a == "--duration") o.duration = std::atof(next().c_str());
    else if (a == "--settle") o.settle = std::atof(next().c_str());
    else if (a == "--period") o.period = std::atof(next().c_str());
    else if (a == "--cycle-time") o.cycle_time = std::atof(next().c_str());
    else if (a == "--end-time") o.end_time = std::atof(next().c_str());
    else if (a == "--timing") o.timing = true;
    else if (a == "--no-step") o.timing_step = false;
    else if (a == "--drive-delay") o.drive_delay = std::atoi(next().c_str());
    else if (a == "--drives") o.drives = std::atoi(next().c_str());
    else if (a == "--cycles") o.cycles = std::atoi(next().c_str());
    else if (a == "--environment") o.environment = next();
    else if (a == "--out") o.out = next();
    else if (a == "--realtime") o.realtime = true;
    else if (a == "--full-tpdo") o.full_tpdo = true;
    else if (a == "--collect-timeout-ms") o.collect_timeout_ms = std::atof(next().c_str());
    else if (a == "--stop-timeout-ms") o.stop_timeout_ms = std::atof(next().c_str());
    else if (a == "--compare-inprocess") o.compare = true;
    else if (a == "--tolerance") o.tolerance = std::atof(next().c_str());
    else if (a == "--watchdog-ms") o.watchdog_ms = std::atof(next().c_str());
    else if (a == "--stall-on-sigusr2") o.stall_on_sigusr2 = std::atoi(next().c_str());
    else usage(("unknown option " + a).c_str());
  }
  if (o.timing) {
    if (o.drives < 1 || o.drives > osftde::sim::kMaxRobotJoints) usage("--timing needs --drives 1..12");
    if (o.cycles < 1) usage("--cycles must be >= 1");
    o.robot = "rotors";
    if (o.period < 0) o.period = 1e-3;
    if (!(o.period >= 1e-4 && o.period <= 1e-2)) usage("--period must be within 0.1..10 ms");
    return o;
  }
  if (o.drives != 0) usage("--drives goes with --timing");
  if (o.drive_delay != 0 && o.drive_delay != 1) usage("--drive-delay is 0 or 1");
  if (o.robot != "paper_3dof" && o.robot != "panda") usage("unknown --robot");
  if (o.robot == "panda" && o.scenario == "paper") o.scenario = "figure_eight";
  if ((o.robot == "paper_3dof") != (o.scenario == "paper"))
    usage("--scenario paper runs on --robot paper_3dof, figure_eight on --robot panda");
  if (o.controller != "osftde") usage("only --controller osftde over CAN");
  if (o.period < 0) o.period = o.robot == "panda" ? 2e-3 : 1e-3;
  if (!(o.period >= 1e-4 && o.period <= 1e-2)) usage("--period must be within 0.1..10 ms");
  if (!(o.cycle_time > 0.0) || !(o.end_time >= 0.0)) usage("--cycle-time must be > 0, --end-time >= 0");
  if (o.stall_on_sigusr2 < 0) usage("--stall-on-sigusr2 must be >= 0");
  return o;
}

bool parse_gauss_error(const std::string& s, osftde::sim::GaussModelError& e) {
  using osftde::sim::GaussModelError;
  for (GaussModelError c : {GaussModelError::none, GaussModelError::alternating_10pct})
    if (s == osftde::sim::to_string(c)) {
      e = c;
      return true;
    }
  return false;
}

bool parse_error(const std::string& s, osftde::sim::PaperModelError& e) {
  using osftde::sim::PaperModelError;
  for (PaperModelError c : {PaperModelError::none, PaperModelError::inertia_5pct, PaperModelError::params_5pct,
                            PaperModelError::payload_5pct})
    if (s == osftde::sim::to_string(c)) {
      e = c;
      return true;
    }
  return false;
}

void print_can_stats(std::FILE* f, const char* name, const osftde::hal::CanStats& s, osftde::hal::CanBusState st) {
  std::fprintf(f,
               "%s: state %s, tx %llu, rx %llu, tx overflows %llu, tx dropped %llu, rx dropped %llu, rx timeouts %llu, "
               "error frames %llu, bus-off %llu\n",
               name, osftde::hal::to_string(st), static_cast<unsigned long long>(s.tx_frames),
               static_cast<unsigned long long>(s.rx_frames), static_cast<unsigned long long>(s.tx_overflows),
               static_cast<unsigned long long>(s.tx_dropped), static_cast<unsigned long long>(s.rx_dropped),
               static_cast<unsigned long long>(s.rx_timeouts), static_cast<unsigned long long>(s.error_frames),
               static_cast<unsigned long long>(s.bus_off));
}

// The firmware's safe stop from the monitor thread: NMT enter pre-operational
// to every node, on every bus, through sockets only this thread uses (nothing
// the control thread touches).
struct MonitorStop {
  osftde::hal::SocketCanIface* ifaces = nullptr;
  int buses = 0;
  std::atomic<int>* frames_sent = nullptr;
  void operator()(osftde::hal::TimeNs now) const {
    using namespace osftde::hal;
    const CanFrame f = canopen::encode_nmt({canopen::NmtCommand::enter_pre_operational, 0});
    int sent = 0;
    for (int b = 0; b < buses; ++b)
      if (ifaces[b].send(f, now + 20 * kNsPerMs) == CanResult::ok) ++sent;
    frames_sent->store(sent);
  }
};
using Monitor = osftde::hal::MonitorThread<MonitorStop>;

// What a scenario run over the bus leaves for the report, whichever scenario.
struct Outcome {
  osftde::hal::ControlLoopStats loop{};
  std::uint64_t running_cycles = 0, expected_cycles = 0;
  bool faulted = false, safe_stop = false, csv_ok = false;
  std::string metrics_text, metrics_json;  // "name value unit" lines; "\"key\": value" pairs
  bool compared = false, same_rows = true;
  double max_difference = 0.0;
  osftde::hal::canopen::CanOpenMaster::ShutDown down{};
};

// Right after the run over the bus, before anything else (results, CSV over a
// slow file system): the loop quick-stopped the drives (or disabled them after
// a stop timeout); every drive to switch on disabled by write + SYNC, then NMT
// pre-operational. Normally one cycle; half a second at most.
// Then what every scenario's run leaves in the Outcome.
template <typename BusResult>
Outcome after_run(osftde::hal::canopen::CanOpenMaster& master, const BusResult& r, std::uint64_t expected_cycles,
                  bool faulted, bool safe_stop) {
  Outcome out;
  out.down = master.shut_down(master.now() + 500 * osftde::hal::kNsPerMs);
  out.loop = r.loop;
  out.running_cycles = r.running_cycles;
  out.expected_cycles = expected_cycles;
  out.faulted = faulted;
  out.safe_stop = safe_stop;
  return out;
}

// Largest |difference| of columns [first, last] over two runs' rows (q, qd, tau).
template <typename Rows>
bool compare_rows(const Rows& a, const Rows& b, std::size_t first, std::size_t last, double& max_diff) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    for (std::size_t c = first; c <= last; ++c) max_diff = std::fmax(max_diff, std::fabs(a[k][c] - b[k][c]));
  return true;
}

std::string format(const char* fmt, double a, double b = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

Outcome run_paper(const Options& opt, osftde::hal::canopen::CanOpenMaster& master,
                  const osftde::sim::RobotJointMap& map, const osftde::sim::BusCaseOptions& bo, Monitor* monitor) {
  using namespace osftde;
  namespace fs = std::filesystem;
  sim::PaperModelError err{};
  if (!parse_error(opt.model_error, err)) usage("unknown --model-error for --scenario paper");
  sim::PaperScenarioOptions o;
  o.period = opt.period;
  o.duration = opt.duration;
  o.settle_time = opt.settle;
  o.realtime = opt.realtime;
  const auto& table = err == sim::PaperModelError::inertia_5pct || err == sim::PaperModelError::params_5pct
                          ? generated::paper_arm_alternating_5pct
                          : generated::paper_arm;
  const sim::NominalInertia nominal{table_matrix<double, 3>(table.nominal_inertia_inverse)};
  // The in-process reference first (before bring-up): after the run the drives
  // are shut down at once, not left waiting on their watchdogs meanwhile.
  sim::BusCaseResult ref;
  if (opt.compare) ref = sim::run_paper_osftde_joint_mapped(map.channel.data(), err, o, nominal, true, opt.drive_delay);
  const sim::BusCaseResult r = sim::run_paper_osftde_over_can(master, err, o, nominal, true, bo);
  if (monitor != nullptr) monitor->stop();  // the run is over: the kicks stop now
  Outcome out = after_run(master, r, static_cast<std::uint64_t>(std::llround((o.settle_time + o.duration) / o.period)) + 1,
                          r.paper.faulted, r.paper.safe_stop);
  out.metrics_text = format("OSFTDE over CAN, paper scenario: max EE deviation %.3f mm, max orientation error %.3f deg",
                            r.paper.max_ee_deviation_m * 1e3, r.paper.max_orientation_error_deg);
  out.metrics_json = format("\"max_ee_deviation_m\": %.9g, \"max_orientation_error_deg\": %.9g",
                            r.paper.max_ee_deviation_m, r.paper.max_orientation_error_deg);
  fs::create_directories(opt.out);
  out.csv_ok = sim::write_case_csv(
      (fs::path(opt.out) / ("hil_osftde_" + std::string(sim::to_string(err)) + ".csv")).string(), r.paper);
  if (opt.compare) {
    out.compared = true;
    out.same_rows = compare_rows(ref.paper.rows, r.paper.rows, 1, 9, out.max_difference);
    out.metrics_text += format("\nin-process through the same joint map: max EE deviation %.3f mm",
                               ref.paper.max_ee_deviation_m * 1e3);
  }
  return out;
}

Outcome run_figure_eight(const Options& opt, osftde::hal::canopen::CanOpenMaster& master,
                         const osftde::sim::RobotJointMap& map, const osftde::sim::BusCaseOptions& bo, Monitor* monitor) {
  using namespace osftde;
  namespace fs = std::filesystem;
  sim::GaussModelError err{};
  if (!parse_gauss_error(opt.model_error, err)) usage("unknown --model-error for --scenario figure_eight");
  sim::GaussScenarioOptions o;
  o.period = opt.period;
  // A_bar for the controller's model, chosen offline at build time (the same
  // as host_sim's: sim/gauss_nominal_inertia.hpp).
  const sim::GaussNominalInertia nominal = sim::gauss_nominal_inertia(err);
  std::printf("figure eight: %.1f s per cycle, period %.1f ms; A_bar = %.4f A(q_rest), worst energy norm %.4f%s\n",
              opt.cycle_time, o.period * 1e3, nominal.scale, nominal.worst_energy_norm,
              nominal.admissible ? "" : " (NOT admissible)");
  if (!nominal.admissible) {  // before bring-up: no drive has been touched
    std::fprintf(stderr, "firmware: configuration refused: no A_bar keeps ||I - A^-1 A_bar|| < 1 on the grid\n");
    std::exit(1);
  }
  // The in-process reference first, as in run_paper.
  sim::FigureEightBusResult ref;
  if (opt.compare)
    ref = sim::run_figure_eight_osftde_joint_mapped(map.channel.data(), err, opt.cycle_time, opt.end_time, o, nominal,
                                                    true, opt.drive_delay);
  const sim::FigureEightBusResult r =
      sim::run_figure_eight_osftde_over_can(master, err, opt.cycle_time, opt.end_time, o, nominal, true, opt.realtime, bo);
  if (monitor != nullptr) monitor->stop();
  const double end_time = opt.end_time > 0.0 ? opt.end_time : o.settle_time + o.ramp_time + o.scored_cycles * opt.cycle_time;
  Outcome out = after_run(master, r, static_cast<std::uint64_t>(std::llround(end_time / o.period)) + 1, r.eight.faulted,
                          r.eight.safe_stop);
  out.metrics_text = format("OSFTDE over CAN, figure eight: RMS tool error %.3f mm, max %.3f mm (scored part)",
                            r.eight.rms_error_m * 1e3, r.eight.max_error_m * 1e3);
  out.metrics_json = format("\"rms_error_m\": %.9g, \"max_error_m\": %.9g", r.eight.rms_error_m, r.eight.max_error_m);
  fs::create_directories(opt.out);
  out.csv_ok = sim::write_gauss_case_csv(
      (fs::path(opt.out) / ("hil_panda_figure_eight_osftde_" + std::string(sim::to_string(err)) + ".csv")).string(),
      r.eight);
  if (opt.compare) {
    out.compared = true;
    out.same_rows = compare_rows(ref.eight.rows, r.eight.rows, 1, 21, out.max_difference);
    out.metrics_text += format("\nin-process through the same joint map: RMS tool error %.3f mm, max %.3f mm",
                               ref.eight.rms_error_m * 1e3, ref.eight.max_error_m * 1e3);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace osftde;
  namespace fs = std::filesystem;
  const Options opt = parse(argc, argv);

  std::signal(SIGINT, [](int) { g_stop.store(true); });
  std::signal(SIGTERM, [](int) { g_stop.store(true); });
  if (opt.realtime) hal::setup_realtime({}).print(stdout);

  // The buses of the group, in --iface order.
  hal::SocketCanIface ifaces[hal::canopen::kMaxBuses];
  hal::CanIface* bus_ptrs[hal::canopen::kMaxBuses] = {};
  int buses = 0;
  std::string rest = opt.ifaces;
  while (!rest.empty() && buses < hal::canopen::kMaxBuses) {
    const auto comma = rest.find(',');
    const std::string name = rest.substr(0, comma);
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    if (!ifaces[buses].open(name.c_str())) {
      std::fprintf(stderr, "firmware: %s\n", ifaces[buses].error_text());
      return 1;
    }
    bus_ptrs[buses] = &ifaces[buses];
    ++buses;
  }

  sim::Robot robot{};
  sim::parse_robot(opt.robot.c_str(), robot);
  // Two buses and no --split: half the joints, rounded up, on the first (as the drive emulator).
  const int dof = sim::robot_dof(robot, opt.drives);
  const int split = opt.split >= 0 ? opt.split : (buses > 1 && dof > 1 ? (dof + 1) / 2 : -1);
  const sim::RobotJointMap map = sim::robot_joint_map(robot, opt.node_base, split, opt.drives);
  if (sim::robot_bus_count(map) > buses) usage("--split puts joints on a second bus: give two --iface names");

  hal::canopen::MasterConfig mc;
  mc.drives = map.joints;
  for (int i = 0; i < map.joints; ++i) mc.channel[static_cast<std::size_t>(i)] = map.channel[static_cast<std::size_t>(i)];
  mc.buses = buses;
  mc.period = static_cast<hal::TimeNs>(std::llround(opt.period * 1e9));
  mc.lean_tpdo1 = !opt.full_tpdo;
  if (!opt.realtime || opt.timing) {
    // Lock-step (and the timing mode, which also runs in the TCG guest): the drives' watchdogs on the firmware (RPDO deadline, heartbeat
    // consumer) and the firmware's on them run on wall time, but a cycle takes
    // as long as the slower side needs. In a TCG guest the first call of each
    // code path pages the binary in over 9p (measured: up to ~90 ms), so the
    // timers get a second instead of the real-time 100-250 ms.
    mc.rpdo_timeout_ms = 1000;
    mc.drive_consumer_ms = 1500;
    mc.heartbeat_timeout = 1500 * hal::kNsPerMs;
    mc.sdo_timeout = 1000 * hal::kNsPerMs;
  }
  hal::canopen::CanOpenMaster master(bus_ptrs, mc);
  for (int b = 0; b < buses; ++b)
    std::printf("bus %d (%s): worst-case load %.1f %% of %.0f kbit/s at %.0f Hz\n", b, ifaces[b].ifname(),
                100.0 * master.bus_utilisation(b), mc.bitrate / 1e3, 1.0 / opt.period);
  if (master.error() != hal::canopen::MasterError::none) {
    std::fprintf(stderr, "firmware: configuration refused: %s\n", master.error_text());
    return 1;
  }

  if (opt.timing) {
    firmware::TimingOptions to;
    to.period = opt.period;
    to.cycles = opt.cycles;
    to.environment = opt.environment.c_str();
    firmware::TimingStep step;
    if (opt.timing_step && firmware::shipped_step(map.joints, step)) to.step = &step;
    fs::create_directories(opt.out);
    const std::string path = (fs::path(opt.out) / ("hil_timing_" + std::to_string(map.joints) + "drives_" +
                                                   std::to_string(buses) + "bus.json")).string();
    std::FILE* f = std::fopen(path.c_str(), "w");
    const int rc = firmware::run_timing(master, mc, to, f);
    if (f != nullptr) std::fclose(f);
    std::printf("firmware: exit %d (%s)\n", rc, path.c_str());
    return rc;
  }

  sim::BusCaseOptions bo;
  // Lock-step: a drive answers when its emulator gets to it; in a TCG guest a
  // SYNC round trip takes ms (the emulator's first live cycle 50-80 ms). 250 ms
  // keeps 3 missed samples (750 ms) inside the drives' 1 s RPDO deadline, so
  // the firmware's own missed-sample tolerance acts first. Real-time pacing
  // keeps the deadline inside the period (half of it).
  bo.collect_timeout = static_cast<hal::TimeNs>(
      (opt.collect_timeout_ms >= 0 ? opt.collect_timeout_ms : (opt.realtime ? opt.period * 1e3 / 2 : 250.0)) * 1e6);
  bo.enable_timeout = opt.realtime ? 2 * hal::kNsPerS : 20 * hal::kNsPerS;  // loop clock: virtual in lock-step
  // The quick stop's own limit on the loop's clock (virtual in lock-step: one
  // period per cycle); past it the drives are disabled (kFaultReactions).
  if (!(opt.stop_timeout_ms > 0.0)) usage("--stop-timeout-ms must be > 0");
  bo.stop_timeout = static_cast<hal::TimeNs>(opt.stop_timeout_ms * 1e6);
  bo.stop = &g_stop;
  bo.actuation_delay = opt.drive_delay;  // the drives actuate at the next SYNC: the estimate must know
  bo.report = opt.realtime ? stdout : nullptr;
  // The control task's monitor: its own thread and its own sockets.
  const double watchdog_ms = opt.watchdog_ms >= 0.0 ? opt.watchdog_ms
                             : opt.realtime         ? 20.0 * opt.period * 1e3
                                                    : 500.0 + static_cast<double>(bo.collect_timeout) * 1e-6;
  hal::Watchdog watchdog;
  hal::SocketCanIface monitor_ifaces[hal::canopen::kMaxBuses];
  std::atomic<int> monitor_frames{0};
  Monitor* monitor = nullptr;
  // Polled every 1/20 of its timeout (at least 1 ms): the stop comes within
  // 1.1 timeouts of the last kick, and the thread costs next to nothing (in a
  // TCG guest every wake-up is dear).
  const hal::TimeNs watchdog_poll = std::max<hal::TimeNs>(hal::kNsPerMs, static_cast<hal::TimeNs>(watchdog_ms * 1e6 / 20));
  Monitor monitor_thread(watchdog, static_cast<hal::TimeNs>(watchdog_ms * 1e6), watchdog_poll,
                         MonitorStop{monitor_ifaces, buses, &monitor_frames});
  if (watchdog_ms > 0.0) {
    for (int b = 0; b < buses; ++b) {
      const hal::CanFilter none{0x7FF, 0x7FF};  // receives nothing but 0x7FF, which CANopen does not use
      if (!monitor_ifaces[b].open(ifaces[b].ifname()) || !monitor_ifaces[b].set_filters(&none, 1)) {
        std::fprintf(stderr, "firmware: monitor: %s\n", monitor_ifaces[b].error_text());
        return 1;
      }
    }
    if (!monitor_thread.start(opt.realtime ? 90 : 0)) {
      std::fprintf(stderr, "firmware: monitor: no thread\n");
      return 1;
    }
    monitor = &monitor_thread;
    bo.watchdog = &watchdog;
    std::printf("watchdog: monitor thread%s, timeout %.1f ms, poll %.1f ms\n",
                opt.realtime ? (monitor_thread.priority_granted() ? " at SCHED_FIFO 90" : " (SCHED_FIFO 90 refused)") : "",
                watchdog_ms, static_cast<double>(watchdog_poll) * 1e-6);
  }
  if (opt.stall_on_sigusr2 > 0) {
    g_stall_on_sigusr2 = opt.stall_on_sigusr2;
    std::signal(SIGUSR2, [](int) { g_stall_ms.store(g_stall_on_sigusr2); });
    bo.stall_ms = &g_stall_ms;
  }
  const Outcome r = opt.scenario == "paper" ? run_paper(opt, master, map, bo, monitor)
                                            : run_figure_eight(opt, master, map, bo, monitor);
  monitor_thread.stop();
  const bool watchdog_fired = monitor != nullptr && monitor_thread.fired();
  if (watchdog_fired)
    std::printf("watchdog: no control cycle for %.1f ms: stop latched, NMT enter pre-operational sent on %d of %d bus(es)\n",
                (monitor_thread.monitor().fired_at() - monitor_thread.monitor().last_progress()) * 1e-6,
                monitor_frames.load(), buses);

  std::printf("shutdown: %s after %d SYNC cycle(s), then NMT pre-operational\n",
              r.down.disabled ? "every live drive switch on disabled or fault" : "NOT every drive disabled",
              r.down.cycles);

  std::printf("bring-up %s%s; run ended in %s (stop reason %s) after %llu running cycles, %llu ticks\n",
              master.error() == hal::canopen::MasterError::none ? "ok" : "FAILED: ",
              master.error() == hal::canopen::MasterError::none ? "" : master.error_text(),
              hal::to_string(r.loop.final_mode), hal::to_string(r.loop.stop_reason),
              static_cast<unsigned long long>(r.running_cycles), static_cast<unsigned long long>(r.loop.loop.ticks_run));
  std::printf("%s\n", r.metrics_text.c_str());
  const auto& bs = master.stats();
  std::printf("master: collects %u, timeouts %u, malformed %u, unexpected %u, tx failures %u, EMCY %u, "
              "heartbeat timeouts %u\n",
              bs.reads, bs.timeouts, bs.malformed_frames, bs.unexpected_frames, bs.tx_failures, bs.emergencies,
              bs.heartbeat_timeouts);
  for (int b = 0; b < buses; ++b) print_can_stats(stdout, ifaces[b].ifname(), ifaces[b].stats(), ifaces[b].state());
  char line[320];
  for (int i = 0; i < map.joints; ++i) {
    master.drive_report(i, line, sizeof line);
    std::printf("%s\n", line);
  }
  // A drive-fault stop says which drive and what its EMCY said caused it
  // (not an error reset that came after).
  if (r.loop.stop_reason == hal::SafeStopReason::drive_fault)
    for (int i = 0; i < map.joints; ++i)
      if (master.fault_report(i, line, sizeof line) > 0) std::printf("drive fault: %s\n", line);

  const bool completed = r.running_cycles == r.expected_cycles;
  int rc = completed && !r.faulted && !r.safe_stop ? 0 : 3;
  if (r.compared) {
    if (!r.same_rows) {
      std::printf("compare: the run over CAN and the in-process run have different lengths\n");
      rc = 4;
    } else {
      std::printf("compare: over CAN vs in-process through the same joint map: max |difference| of q, qd, tau over "
                  "%llu cycles = %.3g (tolerance %.3g)\n",
                  static_cast<unsigned long long>(r.running_cycles), r.max_difference, opt.tolerance);
      if (!(r.max_difference <= opt.tolerance)) rc = 4;
    }
  }
  bool ok = r.csv_ok;
  fs::create_directories(opt.out);
  if (std::FILE* f = std::fopen((fs::path(opt.out) / "hil_summary.json").string().c_str(), "w")) {
    std::fprintf(f,
                 "{\n  \"robot\": \"%s\", \"scenario\": \"%s\", \"ifaces\": \"%s\", \"controller\": \"osftde\", "
                 "\"model_error\": \"%s\", \"period_s\": %.9g,\n"
                 "  \"pacing\": \"%s\", \"running_cycles\": %llu, \"final_mode\": \"%s\", \"stop_reason\": \"%s\",\n"
                 "  %s,\n"
                 "  \"master\": {\"collects\": %u, \"timeouts\": %u, \"malformed\": %u, \"unexpected\": %u, "
                 "\"tx_failures\": %u, \"emcy\": %u, \"heartbeat_timeouts\": %u},\n"
                 "  \"compared_with_inprocess\": %s, \"max_abs_difference\": %.9g,\n"
                 "  \"watchdog_ms\": %.9g, \"watchdog_fired\": %s, \"watchdog_nmt_buses\": %d\n}\n",
                 opt.robot.c_str(), opt.scenario.c_str(), opt.ifaces.c_str(), opt.model_error.c_str(), opt.period,
                 opt.realtime ? "realtime" : "lock-step", static_cast<unsigned long long>(r.running_cycles),
                 hal::to_string(r.loop.final_mode), hal::to_string(r.loop.stop_reason), r.metrics_json.c_str(), bs.reads,
                 bs.timeouts, bs.malformed_frames, bs.unexpected_frames, bs.tx_failures, bs.emergencies,
                 bs.heartbeat_timeouts, r.compared ? "true" : "false", r.max_difference, watchdog_ms,
                 watchdog_fired ? "true" : "false", monitor_frames.load());
    std::fclose(f);
  } else {
    ok = false;
  }
  if (!ok) rc = rc ? rc : 5;
  if (g_stop.load()) std::printf("stopped by signal: drives quick-stopped and set pre-operational\n");
  std::printf("firmware: exit %d\n", rc);
  return rc;
}
