// Host HIL firmware: OSFTDE driving CiA 402 drives over SocketCAN (CANopen,
// cyclic synchronous torque), through the same static loop and control task
// as the in-process runs. Two scenarios: the OSFTDE paper's 3-DOF experiment
// (--robot paper_3dof --scenario paper) and the Gauss paper's figure eight on
// the Panda (--robot panda --scenario figure_eight; seven drives, with two
// --iface names joints 1-4 on the first bus and 5-7 on the second).
//
//   firmware --iface vcan0[,vcan1] [--robot paper_3dof|panda] [--split K] [--node-base 1]
//            | --bus FILE [--iface NAMES] [--robot paper_3dof|panda]
//            [--scenario paper|figure_eight] [--controller osftde] [--model-error E]
//            [--period S] [--duration S] [--settle S] [--cycle-time S] [--end-time S]
//            [--out DIR] [--realtime] [--full-tpdo] [--collect-timeout-ms MS] [--stop-timeout-ms MS]
//            [--compare-inprocess [--tolerance T] [--drive-delay 0|1]] [--watchdog-ms MS]
//            [--stall-on-sigusr2 MS]
//   firmware --timing --iface vcan0[,vcan1] --drives N [--period S] [--cycles K] [--environment TEXT]
//            [--out DIR] [--no-step]
//   firmware --help   (every option, its default and its range; declare_options below)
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
// --bus FILE (docs/bus-file.md): the joint map, the period, the master's
// timings and the interface names from a bus file (targets/robots/*/bus.yml),
// read and checked before any interface is opened (an error: exit 2); --iface
// then renames the file's buses (as many names), --split, --node-base and a
// --period other than its sync_period are refused, and --robot must have as
// many joints as it has nodes. Lock-step relaxes its timings as the defaults'.
//
// Writes DIR/hil_<controller>_<model error>.csv (the scenario's columns,
// measured; figure_eight: hil_<robot>_figure_eight_<controller>_<error>.csv)
// and DIR/hil_summary.json; the timing mode (timing.hpp) DIR/hil_timing_<N>drives_<B>bus.json.
// Exit codes: 0 done, 1 refused (an interface, the configuration, the
// monitor), 2 a usage error, 3 the run did not complete (a stop, a fault, a
// signal), 4 the comparison failed, 5 a result file was not written.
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
#include <filesystem>
#include <string>
#include <vector>

#include "bus_cli.hpp"
#include "cli.hpp"
#include "json_file.hpp"
#include "osftde/hal/canopen/master.hpp"
#include "osftde/hal/canopen/protocol.hpp"
#include "osftde/hal/linux/monitor_thread.hpp"
#include "osftde/hal/linux/realtime.hpp"
#include "osftde/hal/linux/socketcan.hpp"
#include "osftde/sim/bus_file.hpp"
#include "osftde/sim/gauss_nominal_inertia.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/paper_report.hpp"
#include "osftde/sim/paper_scenario.hpp"
#include "osftde/sim/robot_joint_maps.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"
#include "osftde_generated/nominal_inertia_paper_arm_alternating_5pct.hpp"
#include "timing.hpp"

namespace {

using namespace osftde;
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::atomic<bool> g_stop{false};
std::atomic<int> g_stall_ms{0};  // --stall-on-sigusr2: what SIGUSR2 asks of the control thread
int g_stall_on_sigusr2 = 0;

// ---- the command line ------------------------------------------------------

// Every option, parsed (declare_options), then completed by check_options:
// the defaults that depend on other options, the interface names.
struct Options {
  std::string ifaces = "vcan0";           // as given (the summary says it)
  std::vector<std::string> iface_names;   // split at the commas
  std::string robot = "paper_3dof", scenario = "paper", controller = "osftde", model_error = "none";
  int split = -1, node_base = 1;  // split: -1 = half the joints, rounded up, on the first of two buses
  double duration = 4.0, settle = 1.0, period = -1.0, cycle_time = 4.0, end_time = 0.0;
  bool timing = false;  // --timing: the HIL timing mode (timing.hpp) with --drives rotors
  bool no_step = false;  // --no-step: the exchange alone, without the shipped control step
  int drives = 0, cycles = 1000;
  int drive_delay = 0;  // --drive-delay 1: the drives actuate at the next SYNC (the estimate and the comparison know)
  std::string environment = "native";
  std::string out = "results/hil";
  bool realtime = false, full_tpdo = false, compare = false;
  double collect_timeout_ms = -1.0, stop_timeout_ms = 2000.0, tolerance = 0.0;  // collect: -1 = by pacing
  double watchdog_ms = -1.0;  // the monitor's timeout; -1: the default (see the header), 0: no monitor
  int stall_on_sigusr2 = 0;   // ms
  std::string bus;            // --bus FILE; then check_options fills in the two below from it
  sim::RobotJointMap bus_map{};
  hal::canopen::MasterConfig bus_config{};  // without --bus: the defaults, completed by master_config
};

// The model errors of each scenario, by the names sim::to_string gives them.
constexpr sim::PaperModelError kPaperErrors[] = {sim::PaperModelError::none, sim::PaperModelError::inertia_5pct,
                                                 sim::PaperModelError::params_5pct, sim::PaperModelError::payload_5pct};
constexpr sim::GaussModelError kFigureEightErrors[] = {sim::GaussModelError::none,
                                                       sim::GaussModelError::alternating_10pct};
template <typename Errors>
std::vector<std::string> names(const Errors& errors) {
  std::vector<std::string> out;
  for (auto e : errors) out.emplace_back(sim::to_string(e));
  return out;
}

void declare_options(CLI::App& app, Options& o) {
  using cli::NonNegative;
  using cli::Positive;
  const CLI::Range period_range(1e-4, 1e-2);  // 0.1..10 ms
  app.add_option("--iface", o.ifaces,
                 "SocketCAN interface(s), comma-separated: one bus per name, in order (with --bus: the file's "
                 "master.buses, renamed by as many names)");
  app.add_option("--bus", o.bus,
                 "bus file (docs/bus-file.md): joint map, period, timings and interfaces from it, instead of "
                 "--split, --node-base, --period");
  app.add_option("--robot", o.robot, "the robot behind the drives")->check(CLI::IsMember({"paper_3dof", "panda"}));
  app.add_option("--split", o.split,
                 "first joint (0-based) on the second bus (auto: with two buses half the joints, rounded up, on the first)")
      ->check(CLI::Range(0, sim::kMaxRobotJoints))
      ->default_str("auto");
  app.add_option("--node-base", o.node_base, "node id of joint 1 (joint i on node-base + i - 1)")
      ->check(CLI::Range(1, 127));
  app.add_option("--scenario", o.scenario, "paper (paper_3dof) or figure_eight (panda; the Panda's default)")
      ->check(CLI::IsMember({"paper", "figure_eight"}));
  app.add_option("--controller", o.controller, "the controller over CAN")->check(CLI::IsMember({"osftde"}));
  std::vector<std::string> errors = names(kPaperErrors);
  for (const std::string& e : names(kFigureEightErrors))
    if (std::find(errors.begin(), errors.end(), e) == errors.end()) errors.push_back(e);
  app.add_option("--model-error", o.model_error,
                 "the controller's model error; paper: none, inertia_5pct, params_5pct, payload_5pct; "
                 "figure_eight: none, alternating_10pct")
      ->check(CLI::IsMember(errors));
  app.add_option("--period", o.period, "SYNC and control period [s] (auto: 0.001; panda 0.002)")
      ->check(period_range)
      ->default_str("auto");
  app.add_option("--duration", o.duration, "paper: scored time after the settle [s]")->check(Positive);
  app.add_option("--settle", o.settle, "paper: settle time before the swing [s]")->check(NonNegative);
  app.add_option("--cycle-time", o.cycle_time, "figure_eight: time per figure eight [s]")->check(Positive);
  app.add_option("--end-time", o.end_time, "figure_eight: end the run at this time [s] (0: settle + ramp + two cycles)")
      ->check(NonNegative);
  app.add_option("--out", o.out, "directory of the CSV and the JSON summary");
  app.add_flag("--realtime", o.realtime, "pace the SYNC on the wall clock (default: lock-step with the drives)");
  app.add_flag("--full-tpdo", o.full_tpdo, "map the full TPDO1 (default: the lean one)");
  app.add_option("--collect-timeout-ms", o.collect_timeout_ms,
                 "TPDO deadline after the SYNC [ms] (auto: lock-step 250, realtime half the period)")
      ->check(NonNegative)
      ->default_str("auto");
  app.add_option("--stop-timeout-ms", o.stop_timeout_ms, "the quick stop's limit on the loop's clock [ms]")
      ->check(Positive);
  app.add_flag("--compare-inprocess", o.compare,
               "also run the case in-process through the same joint map; exit 4 if they differ beyond --tolerance");
  app.add_option("--tolerance", o.tolerance, "--compare-inprocess: largest |difference| of q, qd, tau allowed")
      ->check(NonNegative);
  app.add_option("--drive-delay", o.drive_delay,
                 "1: the drives actuate a torque at the next SYNC (drive_emulator --rpdo-delay 1)")
      ->check(CLI::IsMember({0, 1}));
  app.add_option("--watchdog-ms", o.watchdog_ms,
                 "the control task's monitor timeout [ms] (0: none; auto: lock-step 500 + the collect timeout, "
                 "realtime 20 periods)")
      ->check(NonNegative)
      ->default_str("auto");
  app.add_option("--stall-on-sigusr2", o.stall_on_sigusr2,
                 "test hook: on SIGUSR2 the control thread sleeps this long after its cycle [ms] (0: off)")
      ->check(NonNegative);
  // The HIL timing mode (timing.hpp), against drive_emulator --robot rotors --drives N.
  app.add_flag("--timing", o.timing, "timing mode: the cyclic exchange with --drives rotors, measured per cycle");
  app.add_option("--drives", o.drives, "timing mode: number of drives (rotors), required with --timing")
      ->check(CLI::Range(1, sim::kMaxRobotJoints))
      ->default_str("");
  app.add_option("--cycles", o.cycles, "timing mode: measured cycles")->check(cli::at_least(1));
  app.add_option("--environment", o.environment, "timing mode: how the kernel's vcan runs (written to the JSON)");
  app.add_flag("--no-step", o.no_step, "timing mode: the exchange alone (with 3 or 7 drives the shipped OSFTDE step "
                                       "runs in each cycle by default)");
  app.footer("Exit codes: 0 done, 1 refused, 2 usage error, 3 run not completed, 4 comparison failed, "
             "5 a result file not written.");
}

bool member(const std::vector<std::string>& set, const std::string& s) {
  return std::find(set.begin(), set.end(), s) != set.end();
}

// --bus: the file read and checked (its errors printed as the reader words
// them, exit 2), its joint map, master configuration, period and interface
// names taken, the options it decides refused.
void apply_bus_file(Options& o, const CLI::App& app) {
  const cli::LoadedBus bus = cli::load_bus_file(o.bus, app, o.period, true);
  const sim::BusFile& f = bus.file;
  const std::string& from = bus.from;
  if (o.full_tpdo && f.lean_tpdo1)
    cli::usage_error("--full-tpdo", "contradicts " + from + ": its TPDO1 maps no torque actual (0x6077)");
  o.bus_map = bus.map;
  o.bus_config = bus.master;
  o.period = f.master.sync_period;
  o.full_tpdo = !f.lean_tpdo1;
  if (o.timing && o.drives == 0) o.drives = bus.map.joints;
  if (app.count("--iface") == 0) {
    o.ifaces.clear();
    for (const std::string& b : f.master.buses) o.ifaces += (o.ifaces.empty() ? "" : ",") + b;
  }
}

// The rules between options and the defaults that depend on them (as the
// firmware's loop and the drive emulator split the joints).
void check_options(Options& o, const CLI::App& app) {
  if (!o.bus.empty()) apply_bus_file(o, app);  // first: the defaults below follow the file
  o.iface_names.clear();
  std::string rest = o.ifaces;
  for (std::size_t comma;; rest.erase(0, comma + 1)) {
    comma = rest.find(',');
    const std::string name = rest.substr(0, comma);
    if (name.empty()) cli::usage_error("--iface", "an empty interface name in '" + o.ifaces + "'");
    o.iface_names.push_back(name);
    if (comma == std::string::npos) break;
  }
  if (o.iface_names.size() > static_cast<std::size_t>(hal::canopen::kMaxBuses))
    cli::usage_error("--iface", "at most " + std::to_string(hal::canopen::kMaxBuses) + " buses");
  const int buses = static_cast<int>(o.iface_names.size());
  if (!o.bus.empty() && buses != o.bus_config.buses)
    cli::usage_error("--iface", std::to_string(buses) + " name(s), but --bus " + o.bus + " has " +
                                    std::to_string(o.bus_config.buses) + " bus(es) in master.buses");
  if (o.timing) {
    if (o.drives == 0) cli::usage_error("--drives", "--timing needs --drives 1.." + std::to_string(sim::kMaxRobotJoints));
    o.robot = "rotors";
    if (o.period < 0) o.period = 1e-3;
  } else {
    if (o.drives != 0) cli::usage_error("--drives", "goes with --timing");
    if (o.robot == "panda" && o.scenario == "paper") o.scenario = "figure_eight";
    if ((o.robot == "paper_3dof") != (o.scenario == "paper"))
      cli::usage_error("--scenario", "paper runs on --robot paper_3dof, figure_eight on --robot panda");
    if (!member(o.scenario == "paper" ? names(kPaperErrors) : names(kFigureEightErrors), o.model_error))
      cli::usage_error("--model-error", "'" + o.model_error + "' is not a model error of --scenario " + o.scenario);
    if (o.period < 0) o.period = o.robot == "panda" ? 2e-3 : 1e-3;
  }
  // Two buses and no --split: half the joints, rounded up, on the first (as the drive emulator).
  sim::Robot robot{};
  sim::parse_robot(o.robot.c_str(), robot);
  const int dof = sim::robot_dof(robot, o.drives);
  if (!o.bus.empty()) {  // the file's buses and nodes: no split
    if (dof != o.bus_map.joints)
      cli::usage_error(o.timing ? "--drives" : "--robot",
                       o.robot + " has " + std::to_string(dof) + " joints, but --bus " + o.bus + " has " +
                           std::to_string(o.bus_map.joints) + " nodes");
    return;
  }
  if (o.split < 0 && buses > 1 && dof > 1) o.split = (dof + 1) / 2;
  if (sim::robot_bus_count(sim::robot_joint_map(robot, o.node_base, o.split, o.drives)) > buses)
    cli::usage_error("--split", "puts joints on a second bus: give two --iface names");
}

// 0 or more: exit with it (after --help, on a usage error); -1: go on.
int parse_command_line(int argc, char** argv, Options& o) {
  CLI::App app{"firmware: OSFTDE over CANopen (SocketCAN) to CiA 402 drives, the paper's 3-DOF scenario or the "
               "Panda's figure eight; --timing: the HIL timing mode",
               "firmware"};
  cli::conventions(app);
  declare_options(app, o);
  return cli::parse(app, argc, argv, [&] { check_options(o, app); });
}

// ---- bring-up: the buses and the master -------------------------------------

struct Buses {
  hal::SocketCanIface ifaces[hal::canopen::kMaxBuses];
  hal::CanIface* ptrs[hal::canopen::kMaxBuses] = {};
  int count = 0;
};

// The buses of the group, in --iface order.
bool open_buses(const Options& opt, Buses& b) {
  for (const std::string& name : opt.iface_names) {
    if (!b.ifaces[b.count].open(name.c_str())) {
      std::fprintf(stderr, "firmware: %s\n", b.ifaces[b.count].error_text());
      return false;
    }
    b.ptrs[b.count] = &b.ifaces[b.count];
    ++b.count;
  }
  return true;
}

sim::RobotJointMap joint_map(const Options& opt) {
  if (!opt.bus.empty()) return opt.bus_map;
  sim::Robot robot{};
  sim::parse_robot(opt.robot.c_str(), robot);
  return sim::robot_joint_map(robot, opt.node_base, opt.split, opt.drives);
}

hal::canopen::MasterConfig master_config(const Options& opt, const sim::RobotJointMap& map, int buses) {
  hal::canopen::MasterConfig mc = opt.bus_config;  // --bus: the file's, complete
  if (opt.bus.empty()) {
    mc.drives = map.joints;
    for (int i = 0; i < map.joints; ++i) mc.channel[static_cast<std::size_t>(i)] = map.channel[static_cast<std::size_t>(i)];
    mc.buses = buses;
    mc.period = static_cast<hal::TimeNs>(std::llround(opt.period * 1e9));
    mc.lean_tpdo1 = !opt.full_tpdo;
  }
  if (!opt.realtime || opt.timing) {
    // Lock-step (and the timing mode, which also runs in the TCG guest): the drives' watchdogs on the firmware (RPDO deadline, heartbeat
    // consumer) and the firmware's on them run on wall time, but a cycle takes
    // as long as the slower side needs. In a TCG guest the first call of each
    // code path pages the binary in over 9p (measured: up to ~90 ms), so the
    // timers get a second instead of the real-time 100-250 ms (at least: a
    // bus file's longer times stay).
    mc.rpdo_timeout_ms = std::max<std::uint16_t>(mc.rpdo_timeout_ms, 1000);
    mc.drive_consumer_ms = std::max<std::uint16_t>(mc.drive_consumer_ms, 1500);
    mc.heartbeat_timeout = std::max<hal::TimeNs>(mc.heartbeat_timeout, 1500 * hal::kNsPerMs);
    mc.sdo_timeout = std::max<hal::TimeNs>(mc.sdo_timeout, 1000 * hal::kNsPerMs);
  }
  return mc;
}

// Prints each bus's worst-case load; false if the master refused the configuration.
bool accept_configuration(const hal::canopen::CanOpenMaster& master, const hal::canopen::MasterConfig& mc,
                          const Buses& b, const Options& opt) {
  for (int i = 0; i < b.count; ++i)
    std::printf("bus %d (%s): worst-case load %.1f %% of %.0f kbit/s at %.0f Hz\n", i, b.ifaces[i].ifname(),
                100.0 * master.bus_utilisation(i), mc.bitrate / 1e3, 1.0 / opt.period);
  if (master.error() != hal::canopen::MasterError::none) {
    std::fprintf(stderr, "firmware: configuration refused: %s\n", master.error_text());
    return false;
  }
  return true;
}

// ---- the timing mode -------------------------------------------------------

// One row of tests/hil/hil_timing.sh's array, indented as a member of it: the
// script joins the files at their last line, "  }".
bool write_timing_row(const std::string& path, const Json& row) {
  const std::string text = cli::json_text(row);
  std::string indented = "  ";
  for (std::size_t i = 0; i < text.size(); ++i) {
    indented += text[i];
    if (text[i] == '\n' && i + 1 < text.size()) indented += "  ";
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  const bool written = std::fputs(indented.c_str(), f) >= 0;
  return std::fclose(f) == 0 && written;
}

int run_timing_mode(const Options& opt, hal::canopen::CanOpenMaster& master, const hal::canopen::MasterConfig& mc,
                    int buses) {
  firmware::TimingOptions to;
  to.period = opt.period;
  to.cycles = opt.cycles;
  to.environment = opt.environment.c_str();
  firmware::TimingStep step;
  if (!opt.no_step && firmware::shipped_step(mc.drives, step)) to.step = &step;
  fs::create_directories(opt.out);
  const std::string path = (fs::path(opt.out) / ("hil_timing_" + std::to_string(mc.drives) + "drives_" +
                                                 std::to_string(buses) + "bus.json")).string();
  Json row;
  int rc = firmware::run_timing(master, mc, to, &row);
  if (rc == 0 && !write_timing_row(path, row)) {
    std::fprintf(stderr, "firmware: cannot write %s\n", path.c_str());
    rc = 5;
  }
  std::printf("firmware: exit %d (%s)\n", rc, path.c_str());
  return rc;
}

// ---- the scenario's run: in-process and over CAN ----------------------------

// The firmware's safe stop from the monitor thread: NMT enter pre-operational
// to every node, on every bus, through sockets only this thread uses (nothing
// the control thread touches).
struct MonitorStop {
  hal::SocketCanIface* ifaces = nullptr;
  int buses = 0;
  std::atomic<int>* frames_sent = nullptr;
  void operator()(hal::TimeNs now) const {
    using namespace hal;
    const CanFrame f = canopen::encode_nmt({canopen::NmtCommand::enter_pre_operational, 0});
    int sent = 0;
    for (int b = 0; b < buses; ++b)
      if (ifaces[b].send(f, now + 20 * kNsPerMs) == CanResult::ok) ++sent;
    frames_sent->store(sent);
  }
};
using Monitor = hal::MonitorThread<MonitorStop>;

// The control task's monitor: its own thread and its own sockets.
struct Monitoring {
  hal::Watchdog watchdog;
  hal::SocketCanIface ifaces[hal::canopen::kMaxBuses];
  std::atomic<int> frames{0};
  double timeout_ms;
  // Polled every 1/20 of its timeout (at least 1 ms): the stop comes within
  // 1.1 timeouts of the last kick, and the thread costs next to nothing (in a
  // TCG guest every wake-up is dear).
  hal::TimeNs poll;
  Monitor thread;
  Monitor* active = nullptr;  // the thread, when it runs

  Monitoring(double timeout, int buses)
      : timeout_ms(timeout),
        poll(std::max<hal::TimeNs>(hal::kNsPerMs, static_cast<hal::TimeNs>(timeout * 1e6 / 20))),
        thread(watchdog, static_cast<hal::TimeNs>(timeout * 1e6), poll, MonitorStop{ifaces, buses, &frames}) {}
  bool fired() const { return active != nullptr && thread.fired(); }
};

sim::BusCaseOptions bus_case_options(const Options& opt) {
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
  bo.stop_timeout = static_cast<hal::TimeNs>(opt.stop_timeout_ms * 1e6);
  bo.stop = &g_stop;
  bo.actuation_delay = opt.drive_delay;  // the drives actuate at the next SYNC: the estimate must know
  bo.report = opt.realtime ? stdout : nullptr;
  return bo;
}

double watchdog_timeout_ms(const Options& opt, const sim::BusCaseOptions& bo) {
  return opt.watchdog_ms >= 0.0 ? opt.watchdog_ms
         : opt.realtime         ? 20.0 * opt.period * 1e3
                                : 500.0 + static_cast<double>(bo.collect_timeout) * 1e-6;
}

// Opens the monitor's sockets and starts its thread (a timeout of 0: none).
bool start_monitor(const Options& opt, const Buses& b, Monitoring& m, sim::BusCaseOptions& bo) {
  if (!(m.timeout_ms > 0.0)) return true;
  for (int i = 0; i < b.count; ++i) {
    const hal::CanFilter none{0x7FF, 0x7FF};  // receives nothing but 0x7FF, which CANopen does not use
    if (!m.ifaces[i].open(b.ifaces[i].ifname()) || !m.ifaces[i].set_filters(&none, 1)) {
      std::fprintf(stderr, "firmware: monitor: %s\n", m.ifaces[i].error_text());
      return false;
    }
  }
  if (!m.thread.start(opt.realtime ? 90 : 0)) {
    std::fprintf(stderr, "firmware: monitor: no thread\n");
    return false;
  }
  m.active = &m.thread;
  bo.watchdog = &m.watchdog;
  std::printf("watchdog: monitor thread%s, timeout %.1f ms, poll %.1f ms\n",
              opt.realtime ? (m.thread.priority_granted() ? " at SCHED_FIFO 90" : " (SCHED_FIFO 90 refused)") : "",
              m.timeout_ms, static_cast<double>(m.poll) * 1e-6);
  return true;
}

// What a scenario run over the bus leaves for the report, whichever scenario.
struct Outcome {
  hal::ControlLoopStats loop{};
  std::uint64_t running_cycles = 0, expected_cycles = 0;
  bool faulted = false, safe_stop = false, csv_ok = false;
  std::string metrics_text;  // "name value unit" lines
  Json metrics_json = Json::object();
  bool compared = false, same_rows = true;
  double max_difference = 0.0;
  hal::canopen::CanOpenMaster::ShutDown down{};
};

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

// The OSFTDE paper's 3-DOF scenario: its case, its two runs and its report.
struct PaperScenario {
  using Result = sim::BusCaseResult;
  static constexpr std::size_t kFirstColumn = 1, kLastColumn = 9;  // q, qd, tau
  sim::PaperModelError err{};
  sim::PaperScenarioOptions o;
  sim::NominalInertia nominal{};

  explicit PaperScenario(const Options& opt) {
    for (auto c : kPaperErrors)
      if (opt.model_error == sim::to_string(c)) err = c;  // one of them (check_options)
    o.period = opt.period;
    o.duration = opt.duration;
    o.settle_time = opt.settle;
    o.realtime = opt.realtime;
    const auto& table = err == sim::PaperModelError::inertia_5pct || err == sim::PaperModelError::params_5pct
                            ? generated::paper_arm_alternating_5pct
                            : generated::paper_arm;
    nominal = sim::NominalInertia{table_matrix<double, 3>(table.nominal_inertia_inverse)};
  }
  bool admissible() const { return true; }
  Result in_process(const Options& opt, const sim::RobotJointMap& map) const {
    return sim::run_paper_osftde_joint_mapped(map.channel.data(), err, o, nominal, true, opt.drive_delay);
  }
  Result over_can(const Options&, hal::canopen::CanOpenMaster& master, const sim::BusCaseOptions& bo) const {
    return sim::run_paper_osftde_over_can(master, err, o, nominal, true, bo);
  }
  std::uint64_t expected_cycles(const Options&) const {
    return static_cast<std::uint64_t>(std::llround((o.settle_time + o.duration) / o.period)) + 1;
  }
  static const sim::PaperCaseResult& run_of(const Result& r) { return r.paper; }
  static std::string metrics_text(const Result& r) {
    return format("OSFTDE over CAN, paper scenario: max EE deviation %.3f mm, max orientation error %.3f deg",
                  r.paper.max_ee_deviation_m * 1e3, r.paper.max_orientation_error_deg);
  }
  static Json metrics_json(const Result& r) {
    return {{"max_ee_deviation_m", r.paper.max_ee_deviation_m},
            {"max_orientation_error_deg", r.paper.max_orientation_error_deg}};
  }
  static std::string reference_text(const Result& ref) {
    return format("\nin-process through the same joint map: max EE deviation %.3f mm", ref.paper.max_ee_deviation_m * 1e3);
  }
  bool write_csv(const Options& opt, const Result& r) const {
    return sim::write_case_csv((fs::path(opt.out) / ("hil_osftde_" + std::string(sim::to_string(err)) + ".csv")).string(),
                               r.paper);
  }
};

// The Gauss paper's figure eight on the Panda.
struct FigureEightScenario {
  using Result = sim::FigureEightBusResult;
  static constexpr std::size_t kFirstColumn = 1, kLastColumn = 21;  // q, qd, tau
  sim::GaussModelError err{};
  sim::GaussScenarioOptions o;
  sim::GaussNominalInertia nominal;

  explicit FigureEightScenario(const Options& opt) {
    for (auto c : kFigureEightErrors)
      if (opt.model_error == sim::to_string(c)) err = c;  // one of them (check_options)
    o.period = opt.period;
    // A_bar for the controller's model, chosen offline at build time (the same
    // as host_sim's: sim/gauss_nominal_inertia.hpp).
    nominal = sim::gauss_nominal_inertia(err);
    std::printf("figure eight: %.1f s per cycle, period %.1f ms; A_bar = %.4f A(q_rest), worst energy norm %.4f%s\n",
                opt.cycle_time, o.period * 1e3, nominal.scale, nominal.worst_energy_norm,
                nominal.admissible ? "" : " (NOT admissible)");
  }
  bool admissible() const {
    if (!nominal.admissible)  // before bring-up: no drive has been touched
      std::fprintf(stderr, "firmware: configuration refused: no A_bar keeps ||I - A^-1 A_bar|| < 1 on the grid\n");
    return nominal.admissible;
  }
  Result in_process(const Options& opt, const sim::RobotJointMap& map) const {
    return sim::run_figure_eight_osftde_joint_mapped(map.channel.data(), err, opt.cycle_time, opt.end_time, o, nominal,
                                                     true, opt.drive_delay);
  }
  Result over_can(const Options& opt, hal::canopen::CanOpenMaster& master, const sim::BusCaseOptions& bo) const {
    return sim::run_figure_eight_osftde_over_can(master, err, opt.cycle_time, opt.end_time, o, nominal, true,
                                                 opt.realtime, bo);
  }
  std::uint64_t expected_cycles(const Options& opt) const {
    const double end = opt.end_time > 0.0 ? opt.end_time : o.settle_time + o.ramp_time + o.scored_cycles * opt.cycle_time;
    return static_cast<std::uint64_t>(std::llround(end / o.period)) + 1;
  }
  static const sim::GaussCaseResult& run_of(const Result& r) { return r.eight; }
  static std::string metrics_text(const Result& r) {
    return format("OSFTDE over CAN, figure eight: RMS tool error %.3f mm, max %.3f mm (scored part)",
                  r.eight.rms_error_m * 1e3, r.eight.max_error_m * 1e3);
  }
  static Json metrics_json(const Result& r) {
    return {{"rms_error_m", r.eight.rms_error_m}, {"max_error_m", r.eight.max_error_m}};
  }
  static std::string reference_text(const Result& ref) {
    return format("\nin-process through the same joint map: RMS tool error %.3f mm, max %.3f mm",
                  ref.eight.rms_error_m * 1e3, ref.eight.max_error_m * 1e3);
  }
  bool write_csv(const Options& opt, const Result& r) const {
    return sim::write_gauss_case_csv(
        (fs::path(opt.out) / ("hil_panda_figure_eight_osftde_" + std::string(sim::to_string(err)) + ".csv")).string(),
        r.eight);
  }
};

// The in-process run through the same joint map (--compare-inprocess), then
// the run over CAN; right after it, before anything else (results, CSV over a
// slow file system), the drives are shut down: the loop quick-stopped them (or
// disabled them after a stop timeout); every drive to switch on disabled by
// write + SYNC, then NMT pre-operational. Normally one cycle; half a second at most.
template <typename Scenario>
Outcome run_scenario(const Scenario& s, const Options& opt, hal::canopen::CanOpenMaster& master,
                     const sim::RobotJointMap& map, const sim::BusCaseOptions& bo, Monitor* monitor) {
  // The in-process reference first (before bring-up): after the run the drives
  // are shut down at once, not left waiting on their watchdogs meanwhile.
  typename Scenario::Result ref;
  if (opt.compare) ref = s.in_process(opt, map);
  const typename Scenario::Result r = s.over_can(opt, master, bo);
  if (monitor != nullptr) monitor->stop();  // the run is over: the kicks stop now
  Outcome out;
  out.down = master.shut_down(master.now() + 500 * hal::kNsPerMs);
  out.loop = r.loop;
  out.running_cycles = r.running_cycles;
  out.expected_cycles = s.expected_cycles(opt);
  out.faulted = Scenario::run_of(r).faulted;
  out.safe_stop = Scenario::run_of(r).safe_stop;
  out.metrics_text = Scenario::metrics_text(r);
  out.metrics_json = Scenario::metrics_json(r);
  fs::create_directories(opt.out);
  out.csv_ok = s.write_csv(opt, r);
  if (opt.compare) {
    out.compared = true;
    out.same_rows = compare_rows(Scenario::run_of(ref).rows, Scenario::run_of(r).rows, Scenario::kFirstColumn,
                                 Scenario::kLastColumn, out.max_difference);
    out.metrics_text += Scenario::reference_text(ref);
  }
  return out;
}

// ---- the report and the summary --------------------------------------------

void print_can_stats(std::FILE* f, const char* name, const hal::CanStats& s, hal::CanBusState st) {
  std::fprintf(f,
               "%s: state %s, tx %llu, rx %llu, tx overflows %llu, tx dropped %llu, rx dropped %llu, rx timeouts %llu, "
               "error frames %llu, bus-off %llu\n",
               name, hal::to_string(st), static_cast<unsigned long long>(s.tx_frames),
               static_cast<unsigned long long>(s.rx_frames), static_cast<unsigned long long>(s.tx_overflows),
               static_cast<unsigned long long>(s.tx_dropped), static_cast<unsigned long long>(s.rx_dropped),
               static_cast<unsigned long long>(s.rx_timeouts), static_cast<unsigned long long>(s.error_frames),
               static_cast<unsigned long long>(s.bus_off));
}

void print_report(const Outcome& r, const hal::canopen::CanOpenMaster& master, const Buses& b, int joints) {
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
  for (int i = 0; i < b.count; ++i) print_can_stats(stdout, b.ifaces[i].ifname(), b.ifaces[i].stats(), b.ifaces[i].state());
  char line[320];
  for (int i = 0; i < joints; ++i) {
    master.drive_report(i, line, sizeof line);
    std::printf("%s\n", line);
  }
  // A drive-fault stop says which drive and what its EMCY said caused it
  // (not an error reset that came after).
  if (r.loop.stop_reason == hal::SafeStopReason::drive_fault)
    for (int i = 0; i < joints; ++i)
      if (master.fault_report(i, line, sizeof line) > 0) std::printf("drive fault: %s\n", line);
}

// 0 done, 3 not completed (a stop, a fault), 4 the comparison failed.
int run_exit_code(const Outcome& r, const Options& opt) {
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
  return rc;
}

// DIR/hil_summary.json (tests/hil/hil_can.py reads it).
bool write_summary(const Options& opt, const Outcome& r, const hal::canopen::CanOpenMaster& master,
                   const Monitoring& m) {
  const auto& bs = master.stats();
  Json s = {{"robot", opt.robot},
            {"scenario", opt.scenario},
            {"ifaces", opt.ifaces},
            {"controller", "osftde"},
            {"model_error", opt.model_error},
            {"period_s", opt.period},
            {"pacing", opt.realtime ? "realtime" : "lock-step"},
            {"running_cycles", r.running_cycles},
            {"final_mode", hal::to_string(r.loop.final_mode)},
            {"stop_reason", hal::to_string(r.loop.stop_reason)}};
  for (const auto& metric : r.metrics_json.items()) s[metric.key()] = metric.value();
  s["master"] = {{"collects", bs.reads},
                 {"timeouts", bs.timeouts},
                 {"malformed", bs.malformed_frames},
                 {"unexpected", bs.unexpected_frames},
                 {"tx_failures", bs.tx_failures},
                 {"emcy", bs.emergencies},
                 {"heartbeat_timeouts", bs.heartbeat_timeouts}};
  s["compared_with_inprocess"] = r.compared;
  s["max_abs_difference"] = r.max_difference;
  s["watchdog_ms"] = m.timeout_ms;
  s["watchdog_fired"] = m.fired();
  s["watchdog_nmt_buses"] = m.frames.load();
  fs::create_directories(opt.out);
  return cli::write_json_file((fs::path(opt.out) / "hil_summary.json").string(), s);
}

// The scenario mode: monitor, run, report, summary.
template <typename Scenario>
int run_scenario_mode(const Options& opt, hal::canopen::CanOpenMaster& master, const sim::RobotJointMap& map,
                      const Buses& b) {
  sim::BusCaseOptions bo = bus_case_options(opt);
  Monitoring monitor(watchdog_timeout_ms(opt, bo), b.count);
  if (!start_monitor(opt, b, monitor, bo)) return 1;
  if (opt.stall_on_sigusr2 > 0) {
    g_stall_on_sigusr2 = opt.stall_on_sigusr2;
    std::signal(SIGUSR2, [](int) { g_stall_ms.store(g_stall_on_sigusr2); });
    bo.stall_ms = &g_stall_ms;
  }
  const Scenario scenario(opt);
  if (!scenario.admissible()) return 1;
  const Outcome r = run_scenario(scenario, opt, master, map, bo, monitor.active);
  monitor.thread.stop();
  if (monitor.fired())
    std::printf("watchdog: no control cycle for %.1f ms: stop latched, NMT enter pre-operational sent on %d of %d bus(es)\n",
                (monitor.thread.monitor().fired_at() - monitor.thread.monitor().last_progress()) * 1e-6,
                monitor.frames.load(), b.count);
  print_report(r, master, b, map.joints);
  int rc = run_exit_code(r, opt);
  const bool written = write_summary(opt, r, master, monitor) && r.csv_ok;
  if (!written) rc = rc ? rc : 5;
  if (g_stop.load()) std::printf("stopped by signal: drives quick-stopped and set pre-operational\n");
  std::printf("firmware: exit %d\n", rc);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (const int rc = parse_command_line(argc, argv, opt); rc >= 0) return rc;

  std::signal(SIGINT, [](int) { g_stop.store(true); });
  std::signal(SIGTERM, [](int) { g_stop.store(true); });
  if (opt.realtime) hal::setup_realtime({}).print(stdout);

  // Bring-up: the buses, the joint map, the master's configuration.
  if (!opt.bus.empty())
    std::printf("bus file %s: %d drives on %s, period %.3f ms\n", opt.bus.c_str(), opt.bus_map.joints,
                opt.ifaces.c_str(), opt.period * 1e3);
  Buses buses;
  if (!open_buses(opt, buses)) return 1;
  const sim::RobotJointMap map = joint_map(opt);
  const hal::canopen::MasterConfig mc = master_config(opt, map, buses.count);
  hal::canopen::CanOpenMaster master(buses.ptrs, mc);
  if (!accept_configuration(master, mc, buses, opt)) return 1;

  if (opt.timing) return run_timing_mode(opt, master, mc, buses.count);
  return opt.scenario == "paper" ? run_scenario_mode<PaperScenario>(opt, master, map, buses)
                                 : run_scenario_mode<FigureEightScenario>(opt, master, map, buses);
}
