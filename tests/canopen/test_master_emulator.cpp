// The firmware's CANopen master against the drive emulator over the in-memory
// bus: two independent implementations of CiA 301/402 meeting at the frames,
// virtual time, no threads, no kernel. The HIL checks (tests/hil) run the
// same pair over vcan with the real SocketCAN driver.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "osftde/hal/canopen/master.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/sim/drive_emulator.hpp"
#include "osftde/sim/gauss_nominal_inertia.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/paper_scenario.hpp"
#include "osftde/sim/planar_plant.hpp"
#include "osftde/sim/rigid_body_plant.hpp"
#include "osftde/sim/robot_joint_maps.hpp"
#include "osftde/sim/virtual_can.hpp"
#include "osftde_generated/nominal_inertia_paper_arm.hpp"
#include "alloc_counter.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using hal::kNsPerMs;

namespace {

// The paper arm's drives on one virtual bus, the master on another endpoint.
struct Rig {
  sim::VirtualCanBus can;
  sim::VirtualCanBus::Endpoint* fw = can.open();
  sim::VirtualCanBus::Endpoint* emu = can.open();
  sim::PlanarPlant<double, 3> plant{plant_config()};
  sim::PlantAdapter<sim::PlanarPlant<double, 3>> adapter{plant};
  sim::RobotJointMap map = sim::robot_joint_map(sim::Robot::paper_3dof);
  sim::DriveEmulator emulator;
  hal::canopen::MasterConfig mc = master_config(map);

  static sim::PlanarPlant<double, 3>::Config plant_config() {
    sim::PlanarPlant<double, 3>::Config c;
    c.model = paper_3dof_arm<double>();
    c.period = 1e-3;
    c.substeps = 10;
    return c;
  }
  static hal::canopen::MasterConfig master_config(const sim::RobotJointMap& m) {
    hal::canopen::MasterConfig c;
    c.drives = m.joints;
    for (int i = 0; i < m.joints; ++i) c.channel[static_cast<std::size_t>(i)] = m.channel[static_cast<std::size_t>(i)];
    c.lean_tpdo1 = true;  // three drives at 1 kHz on 1 Mbit/s: see BusLoad tests
    return c;
  }

  explicit Rig(int rpdo_delay = 0) {
    plant.reset(sim::PaperScenarioOptions{}.initial_posture);
    hal::CanIface* buses[1] = {emu};
    sim::DriveEmulatorOptions eo;
    eo.rpdo_delay = rpdo_delay;
    CHECK_TRUE(emulator.setup(adapter, map.channel.data(), map.joints, buses, 1, eo));
    // Whenever the firmware waits on an empty queue, the drives run until its deadline.
    fw->set_idle_hook([](void* self, hal::TimeNs deadline) { static_cast<Rig*>(self)->emulator.service(deadline); },
                      this);
    fw->set_advance_on_timeout(true);
    emulator.power_on();
  }

  // The firmware's master on this rig's bus, with the rig's (possibly edited) configuration.
  hal::canopen::CanOpenMaster make_master() {
    hal::CanIface* buses[1] = {fw};
    return hal::canopen::CanOpenMaster(buses, mc);
  }

  // An emulator fault on `joint` (0-based) from `start_cycle` on.
  void schedule(int joint, sim::FaultSpec::Kind kind, std::uint64_t start_cycle = 0, double value = 0.0) {
    sim::FaultSpec f;
    f.joint = joint;
    f.kind = kind;
    f.start_cycle = start_cycle;
    f.value = value;
    CHECK(emulator.schedule_fault(f));
  }

  // Bring-up to done, polling as the loop would (once per tick, after the tick's SYNC).
  hal::BringUp bring_up(hal::canopen::CanOpenMaster& m, int max_ticks = 5000) {
    hal::BringUp b = hal::BringUp::in_progress;
    for (int t = 0; t < max_ticks && b == hal::BringUp::in_progress; ++t) {
      m.poll(can.now());
      m.sync(can.now());
      b = m.bring_up(can.now());
      can.advance(kNsPerMs / 4);
    }
    return b;
  }
};

sim::NominalInertia paper_nominal() {
  return {table_matrix<double, 3>(generated::paper_arm.nominal_inertia_inverse)};
}

// A short paper case: 0.2 s hold, then `duration` of swing.
sim::PaperScenarioOptions short_options(double duration) {
  sim::PaperScenarioOptions o;
  o.settle_time = 0.2;
  o.duration = duration;
  return o;
}

// The short case over the master.
sim::BusCaseResult run_short_case(hal::canopen::CanOpenMaster& master, double duration,
                                  hal::TimeNs collect_timeout = 5 * kNsPerMs, int actuation_delay = 0) {
  sim::BusCaseOptions b;
  b.collect_timeout = collect_timeout;
  b.actuation_delay = actuation_delay;
  return sim::run_paper_osftde_over_can(master, sim::PaperModelError::none, short_options(duration), paper_nominal(),
                                        true, b);
}

// The short case in-process through the joint map (torque_delay: JointMapBus).
sim::BusCaseResult run_short_case_in_process(const sim::RobotJointMap& map, double duration, int torque_delay = 0,
                                             int told_delay = -1) {
  return sim::run_paper_osftde_joint_mapped(map.channel.data(), sim::PaperModelError::none, short_options(duration),
                                            paper_nominal(), true, torque_delay, told_delay);
}

// Largest |a - b| over columns first..last of two runs' rows (over the rows both have).
template <typename Rows>
double max_row_difference(const Rows& a, const Rows& b, std::size_t first, std::size_t last) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k)
    for (std::size_t c = first; c <= last; ++c) d = std::fmax(d, std::fabs(a[k][c] - b[k][c]));
  return d;
}

}  // namespace

TEST_GROUP(MasterWithEmulator){};

TEST(MasterWithEmulator, BringUpConfiguresEveryDriveBySdoAndStartsIt) {
  Rig rig;
  auto master = rig.make_master();
  const hal::BringUp b = rig.bring_up(master);
  STRCMP_EQUAL("", master.error_text());
  CHECK(b == hal::BringUp::done);
  rig.emulator.service(rig.can.now());  // the drives take the NMT start
  for (int i = 0; i < 3; ++i) {
    const sim::EmulatedDrive& d = rig.emulator.drive(i);
    CHECK(d.nmt_state() == hal::canopen::NmtState::operational);
    std::uint32_t v = 0;
    CHECK(d.read_object(0x6060, 0, v));
    CHECK_EQUAL(10u, v);                       // cyclic synchronous torque
    CHECK(d.read_object(0x1A00, 0, v));
    CHECK_EQUAL(2u, v);                        // lean TPDO1: statusword + position
    CHECK(d.read_object(0x1600, 2, v));
    CHECK_EQUAL(0x60710010u, v);               // RPDO1 entry 2: target torque, 16 bits
    CHECK(d.read_object(0x1400, 1, v));
    CHECK_EQUAL(0x201u + static_cast<unsigned>(i), v);  // valid (bit 31 clear) again
    CHECK(d.read_object(0x6072, 0, v));
    CHECK_EQUAL(rig.map.channel[static_cast<std::size_t>(i)].max_torque_per_mille, v);
    CHECK(d.read_object(0x1016, 1, v));
    CHECK_EQUAL(0x7Fu << 16 | 250u, v);        // consumer of the firmware's heartbeat
  }
}

TEST(MasterWithEmulator, BringUpReadsEachDrivesDeviceNameInSegments) {
  Rig rig;
  // A listener on node 1's SDO channel (both directions).
  sim::VirtualCanBus::Endpoint* tap = rig.can.open();
  const hal::CanFilter channel[2] = {{0x601, 0x7FF}, {0x581, 0x7FF}};
  CHECK(tap->set_filters(channel, 2));
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::done);
  for (int i = 0; i < 3; ++i) STRCMP_EQUAL("OSFTDE drive", master.drive(i).device_name);
  // The frames of 0x1008, as CiA 301 writes them: initiate upload; its segmented answer with the
  // size 12; segment requests t 0 and t 1; 7 bytes, then 5 (t 1, n 2, c 1).
  std::vector<hal::CanFrame> frames;
  hal::CanFrame f;
  while (tap->receive(f, rig.can.now()) == hal::CanResult::ok) frames.push_back(f);
  LONGS_EQUAL(0, tap->stats().rx_dropped);
  const std::uint32_t ids[6] = {0x601, 0x581, 0x601, 0x581, 0x601, 0x581};
  const std::uint8_t expected[6][8] = {{0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}, {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0},
                                       {0x60, 0, 0, 0, 0, 0, 0, 0},          {0x00, 'O', 'S', 'F', 'T', 'D', 'E', ' '},
                                       {0x70, 0, 0, 0, 0, 0, 0, 0},          {0x15, 'd', 'r', 'i', 'v', 'e', 0, 0}};
  std::size_t at = 0;
  while (at < frames.size() && !(frames[at].id == 0x601 && frames[at].data[0] == 0x40 && frames[at].data[1] == 0x08 &&
                                 frames[at].data[2] == 0x10))
    ++at;
  CHECK_TEXT(at + 6 <= frames.size(), "the upload of 0x1008 is on the bus");
  for (std::size_t k = 0; k < 6 && at + k < frames.size(); ++k) {
    const hal::CanFrame& g = frames[at + k];
    UNSIGNED_LONGS_EQUAL(ids[k], g.id);
    LONGS_EQUAL(8, g.dlc);
    for (std::size_t b = 0; b < 8; ++b) LONGS_EQUAL(expected[k][b], g.data[b]);
  }
}

TEST(MasterWithEmulator, BringUpRefusesADriveWhoseRatedTorqueDiffersFromTheJointMap) {
  Rig rig;
  rig.mc.channel[1].rated_torque = 0.03;  // the drive says 0.02 N m
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::failed);
  CHECK(master.error() == hal::canopen::MasterError::mismatch);
  STRCMP_CONTAINS("drive 1 (bus 0, node 2): 0x6076:00 is 0x", master.error_text());
  STRCMP_CONTAINS("the joint map needs 0x0000001E", master.error_text());  // 30 mN m
}

TEST(MasterWithEmulator, BringUpFailsClearlyWhenADriveIsMissing) {
  Rig rig;
  rig.mc.drives = 4;  // a fourth drive, node 4, that nobody emulates
  rig.mc.channel[3] = rig.mc.channel[2];
  rig.mc.channel[3].node = 4;
  rig.mc.period = 2 * kNsPerMs;  // four drives do not fit 1 ms on 1 Mbit/s
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::failed);
  CHECK(master.error() == hal::canopen::MasterError::no_boot_up);
  STRCMP_CONTAINS("drive 3 (bus 0, node 4): no boot-up message", master.error_text());
}

TEST(MasterWithEmulator, BringUpReadsTheModeDisplayBackAfterNmtStartAndRefusesAWrongMode) {
  // A good drive: 0x6061 = 10 after its first SYNC cycle in operational, then done.
  {
    Rig rig;
    auto master = rig.make_master();
    CHECK(rig.bring_up(master) == hal::BringUp::done);
    for (int i = 0; i < 3; ++i) {
      std::uint32_t v = 0;
      CHECK(rig.emulator.drive(i).read_object(0x6061, 0, v));
      CHECK_EQUAL(10u, v);
      CHECK(master.drive(i).configured);
    }
    // Read after the drives' first SYNC cycle, and one SYNC only (none per tick while waiting).
    CHECK_EQUAL(1u, rig.emulator.counters().syncs);
    CHECK_EQUAL(1u, rig.emulator.counters().cycles);
  }
  // Drive 2 answers the 0x6060 write but stays in its old mode (0, none).
  Rig rig;
  rig.schedule(1, sim::FaultSpec::Kind::mode_refused);
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::failed);
  CHECK(master.error() == hal::canopen::MasterError::mismatch);
  STRCMP_CONTAINS("drive 1 (bus 0, node 2): 0x6061:00 (mode display) is 0 after NMT start, not 10", master.error_text());
  // Nothing was enabled: every drive still switch on disabled.
  for (int i = 0; i < 3; ++i) CHECK(rig.emulator.drive(i).state() == hal::cia402::State::switch_on_disabled);
}

TEST(MasterWithEmulator, ADriveThatBootsAgainFailsBringUpOrStaysLostAfterIt) {
  // NMT reset node from a third party on the bus: the drive boots again with
  // its defaults. During configuration that fails bring-up ...
  {
    Rig rig;
    sim::VirtualCanBus::Endpoint* other = rig.can.open();
    auto master = rig.make_master();
    hal::BringUp b = hal::BringUp::in_progress;
    bool reset_sent = false;
    for (int t = 0; t < 5000 && b == hal::BringUp::in_progress; ++t) {
      std::uint32_t v = 0;
      // Once the configuration is under way (0x6060 written: 10, its default is 0).
      if (!reset_sent && rig.emulator.drive(1).read_object(0x6060, 0, v) && v == 10u) {
        CHECK(other->send(hal::canopen::encode_nmt({hal::canopen::NmtCommand::reset_node, 2}), rig.can.now()) ==
              hal::CanResult::ok);
        reset_sent = true;
      }
      master.poll(rig.can.now());
      master.sync(rig.can.now());
      b = master.bring_up(rig.can.now());
      rig.can.advance(kNsPerMs / 4);
    }
    CHECK(reset_sent);
    CHECK(b == hal::BringUp::failed);
    STRCMP_EQUAL("no_boot_up", hal::canopen::to_string(master.error()));
    STRCMP_CONTAINS("drive 1 (bus 0, node 2): booted again during configuration", master.error_text());
  }
  // ... after bring-up the drive is lost for good: its later heartbeats (pre-operational) do not restore it.
  Rig rig;
  sim::VirtualCanBus::Endpoint* other = rig.can.open();
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::done);
  CHECK_FALSE(master.drive(1).heartbeat_lost);
  CHECK(other->send(hal::canopen::encode_nmt({hal::canopen::NmtCommand::reset_node, 2}), rig.can.now()) ==
        hal::CanResult::ok);
  rig.emulator.service(rig.can.now() + kNsPerMs);
  // Its default heartbeat time is 0: the third party turns it on, so heartbeats do come.
  hal::canopen::SdoMessage hb_time{hal::canopen::SdoKind::download_request, 0x1017, 0, 20, 2};
  CHECK(other->send(hal::canopen::encode_sdo(hb_time, 2), rig.can.now()) == hal::CanResult::ok);
  for (int k = 0; k < 300; ++k) {  // 300 ms: several heartbeats of the rebooted drive
    const hal::TimeNs t = rig.can.now();
    master.sync(t);
    master.collect(t + 2 * kNsPerMs);
    master.poll(rig.can.now());
    rig.can.advance(kNsPerMs);
  }
  CHECK(master.drive(1).rebooted);
  CHECK(master.drive(1).nmt == hal::canopen::NmtState::pre_operational);  // a heartbeat came after the boot-up
  CHECK(master.drive(1).heartbeat_lost);
  CHECK(master.drives().link_lost);
  CHECK_FALSE(master.drive(0).heartbeat_lost);
}

TEST(MasterWithEmulator, BringUpFailsClearlyWhenAStartedDriveSendsNoTpdo) {
  // Drive 3 answers every SDO and takes NMT start, but every TPDO of it is lost.
  Rig rig;
  rig.schedule(2, sim::FaultSpec::Kind::drop, 0, 1.0);
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::failed);
  STRCMP_EQUAL("no_tpdo", hal::canopen::to_string(master.error()));
  STRCMP_CONTAINS("drive 2 (bus 0, node 3): no TPDO after NMT start and SYNC", master.error_text());
  CHECK(rig.emulator.drive(2).nmt_state() == hal::canopen::NmtState::operational);
}

TEST(MasterWithEmulator, PaperScenarioOverTheBusEqualsTheInProcessRunThroughTheJointMap) {
  Rig rig;
  auto master = rig.make_master();
  const sim::BusCaseResult can = run_short_case(master, 0.6);
  const sim::BusCaseResult ref = run_short_case_in_process(rig.map, 0.6);
  CHECK(master.error() == hal::canopen::MasterError::none);
  CHECK(can.loop.stop_reason == hal::SafeStopReason::requested);  // the run's end, not a fault
  CHECK(can.loop.final_mode == hal::ControlMode::stopped);
  CHECK_EQUAL(801u, can.running_cycles);
  CHECK_EQUAL(ref.paper.rows.size(), can.paper.rows.size());
  DOUBLES_EQUAL(0.0, max_row_difference(ref.paper.rows, can.paper.rows, 0, 9), 0.0);  // the same system, number for number
  CHECK(can.paper.max_ee_deviation_m < 1e-3);
  CHECK(can.paper.max_ee_deviation_m > 0.0);
  // The arm moved: the orientation swing ran.
  CHECK(std::fabs(can.paper.rows.back()[14] - can.paper.rows.front()[14]) > 1e-3);
  // Every drive was quick-stopped and holds on its brake.
  for (int i = 0; i < 3; ++i) CHECK(rig.emulator.drive(i).brake_engaged());
}

TEST(MasterWithEmulator, DrivesThatActuateAtTheNextSyncEqualTheInProcessRunWithOneCycleOfTorqueDelay) {
  // A real CiA 402 drive applies a synchronous RPDO from the next SYNC on: the
  // torque the firmware computes in cycle k acts one period later than on the
  // in-process bus. The emulator with rpdo_delay 1 and the in-process run
  // through a joint map that holds each torque back one cycle are again the
  // same system; the delay itself changes the run. The control task is told
  // (actuation_delay 1), as the in-process run is: the estimate takes the
  // torque that acted over the last period, the one written the cycle before
  // (the accuracy: the next test).
  Rig rig(/*rpdo_delay=*/1);
  auto master = rig.make_master();
  const sim::BusCaseResult can = run_short_case(master, 0.6, 5 * kNsPerMs, /*actuation_delay=*/1);
  const sim::BusCaseResult delayed = run_short_case_in_process(rig.map, 0.6, /*torque_delay=*/1);
  const sim::BusCaseResult prompt = run_short_case_in_process(rig.map, 0.6);
  CHECK(can.loop.stop_reason == hal::SafeStopReason::requested);
  CHECK_EQUAL(801u, can.running_cycles);
  CHECK_EQUAL(delayed.paper.rows.size(), can.paper.rows.size());
  DOUBLES_EQUAL(0.0, max_row_difference(delayed.paper.rows, can.paper.rows, 1, 9), 0.0);
  CHECK(max_row_difference(prompt.paper.rows, can.paper.rows, 1, 9) > 1e-6);
  CHECK(!can.paper.faulted);
}

TEST(MasterWithEmulator, DrivesThatActuateAtTheNextSyncCostNothingOnceTheEstimateIsTold) {
  // The whole paper scenario (1 s hold, 4 s swing) through the joint map:
  // with drives one SYNC late the estimate not told takes the torque it
  // computed for the one that acted and is ten times off the prompt drives'
  // max EE deviation; told (ControlTask::Config::actuation_delay = 1, the
  // firmware's --drive-delay 1), it is not worse than with prompt drives.
  Rig rig;
  auto run = [&](int torque_delay, int told_delay) {
    return sim::run_paper_osftde_joint_mapped(rig.map.channel.data(), sim::PaperModelError::none,
                                              sim::PaperScenarioOptions{}, paper_nominal(), false, torque_delay,
                                              told_delay);
  };
  const sim::BusCaseResult prompt = run(0, 0), told = run(1, 1), not_told = run(1, 0);
  std::printf("\n  max EE deviation: prompt drives %.4f mm; drives one SYNC late: told %.4f mm, not told %.4f mm\n",
              prompt.paper.max_ee_deviation_m * 1e3, told.paper.max_ee_deviation_m * 1e3,
              not_told.paper.max_ee_deviation_m * 1e3);
  CHECK(!told.paper.faulted && !told.paper.safe_stop);
  CHECK(told.paper.max_ee_deviation_m <= prompt.paper.max_ee_deviation_m);
  CHECK(not_told.paper.max_ee_deviation_m > 5 * prompt.paper.max_ee_deviation_m);
}

TEST(MasterWithEmulator, ADriveFaultStopsEveryDriveAndIsReported) {
  Rig rig;
  rig.schedule(1, sim::FaultSpec::Kind::fault, 300, 0x2310);
  auto master = rig.make_master();
  const sim::BusCaseResult can = run_short_case(master, 0.6, 5 * kNsPerMs);
  CHECK(can.loop.stop_reason == hal::SafeStopReason::drive_fault);
  CHECK(can.loop.final_mode == hal::ControlMode::stopped);
  CHECK(can.running_cycles < 801u);
  CHECK_EQUAL(0x2310, master.drive(1).last_emcy);
  CHECK(master.stats().emergencies >= 1u);
  CHECK(rig.emulator.drive(1).state() == hal::cia402::State::fault);
  for (int i : {0, 2}) CHECK(rig.emulator.drive(i).brake_engaged());
  // The stop's report names the drive and what caused its fault; the other drives have none.
  char line[320];
  CHECK(master.fault_report(1, line, sizeof line) > 0);
  STRCMP_EQUAL("drive 1 (bus 0, node 2, \"OSFTDE drive\"): fault, caused by EMCY 0x2310 continuous over-current "
               "(error register 0x03)",
               line);
  for (int i : {0, 2}) LONGS_EQUAL(0, master.fault_report(i, line, sizeof line));
}

TEST(MasterWithEmulator, TheErrorResetOfAFaultResetDoesNotHideWhatCausedTheFault) {
  // Drive 1 faults with 0x2310; the master resets it (enable requested: the
  // controlword's bit 7 edge), the drive clears its errors and says so with
  // EMCY 0x0000, and is enabled again. The cause stays 0x2310.
  Rig rig;
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::done);
  master.request(hal::DriveRequest::enable);
  const double zero[3] = {0.0, 0.0, 0.0};
  bool faulted = false, enabled_again = false;
  for (int k = 0; k < 60; ++k) {
    if (k == 10) {
      CHECK(master.drives().all_enabled);
      rig.emulator.drive(1).inject_fault(0x2310, rig.can.now());
    }
    const hal::TimeNs t = rig.can.now();
    master.sync(t);
    CHECK(master.collect(t + 5 * kNsPerMs) == hal::BusResult::ok);
    faulted = faulted || master.drive(1).state == hal::cia402::State::fault;
    enabled_again = faulted && master.drives().all_enabled;
    master.write(zero);
    master.poll(rig.can.now());
    rig.can.advance(kNsPerMs);
  }
  CHECK(faulted);
  CHECK(enabled_again);
  const hal::canopen::DriveView& v = master.drive(1);
  LONGS_EQUAL(2, v.emcy_count);
  hal::canopen::EmcyRecord newest, before;
  CHECK(v.emcy(0, newest) && v.emcy(1, before));
  LONGS_EQUAL(0x0000, newest.code);   // the error reset, kept in the history
  LONGS_EQUAL(0x00, newest.error_register);
  LONGS_EQUAL(0x2310, before.code);
  LONGS_EQUAL(0x03, before.error_register);  // generic + current
  LONGS_EQUAL(0x2310, v.last_emcy);   // not overwritten by the reset
  LONGS_EQUAL(0x2310, v.fault_cause.code);
  LONGS_EQUAL(0x03, v.fault_cause.error_register);
  char line[320];
  master.drive_report(1, line, sizeof line);
  STRCMP_CONTAINS("fault caused by 0x2310 continuous over-current (error register 0x03)", line);
  STRCMP_CONTAINS("newest first: 0x0000/0x00, 0x2310/0x03", line);
  CHECK(master.fault_report(1, line, sizeof line) > 0);  // it was in fault since bring-up
  STRCMP_CONTAINS("caused by EMCY 0x2310", line);
}

TEST(MasterWithEmulator, ADriveThatStopsAnsweringEndsInASafeStopAfterTheMissedSamples) {
  Rig rig;
  rig.schedule(2, sim::FaultSpec::Kind::silence, 200);
  auto master = rig.make_master();
  const sim::BusCaseResult can = run_short_case(master, 0.6, 2 * kNsPerMs);
  STRCMP_EQUAL("missed_samples", hal::to_string(can.loop.stop_reason));
  // The silent drive cannot report standstill: after the stop timeout, torque off and fault.
  CHECK(can.loop.final_mode == hal::ControlMode::fault);
  CHECK(master.stats().timeouts >= 4u);
  CHECK(can.running_cycles < 801u);
}

TEST(MasterWithEmulator, ADriveWhoseHeartbeatIsLostIsNotWaitedForInCollect) {
  // Drive 2 goes silent at cycle 50. Until its heartbeat times out (250 ms),
  // each collect waits its whole deadline for it; from then on the live
  // drives' samples end the wait, and the result is still a timeout (drive 2
  // is not valid), so the control task's missed-sample count goes on.
  Rig rig;
  rig.schedule(2, sim::FaultSpec::Kind::silence, 50);
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::done);
  master.request(hal::DriveRequest::enable);
  const double zero[3] = {0.0, 0.0, 0.0};
  const hal::TimeNs deadline = 20 * kNsPerMs;
  int complete = 0, waited_full = 0, not_waited = 0;
  for (int k = 0; k < 120; ++k) {
    const bool lost = master.drive(2).heartbeat_lost;  // as poll() left it last cycle
    const hal::TimeNs t = rig.can.now();
    master.sync(t);
    const hal::BusResult r = master.collect(t + deadline);
    const hal::TimeNs waited = rig.can.now() - t;
    master.write(zero);
    master.poll(rig.can.now());
    rig.can.advance(kNsPerMs);
    if (r == hal::BusResult::ok) {
      CHECK(waited < kNsPerMs);
      ++complete;
      continue;
    }
    CHECK(r == hal::BusResult::timeout);
    CHECK_FALSE(master.valid(2));
    CHECK(master.valid(0) && master.valid(1));
    if (!lost) {
      CHECK(waited >= deadline);
      ++waited_full;
    } else {
      CHECK(waited < kNsPerMs);
      ++not_waited;
    }
  }
  // Silent from the emulator's cycle 50; its last heartbeat 0-50 ms before
  // that, so the 250 ms consumer time runs out after 200-250 ms: 10-12 cycles
  // of 21 ms (deadline + the period), then no more waiting.
  CHECK(complete >= 48 && complete <= 50);
  CHECK(waited_full >= 9 && waited_full <= 13);
  CHECK_EQUAL(120 - complete - waited_full, not_waited);
  CHECK_EQUAL(1u, master.stats().heartbeat_timeouts);
  CHECK(master.drives().link_lost);
}

TEST(MasterWithEmulator, HeartbeatsQueuedWhileTheMasterWasLateAreReadBeforeTheConsumerJudges) {
  // The master is held off for 400 ms after a cycle (more than its 250 ms
  // consumer time) while the drives run on and queue their heartbeats for
  // it: its next poll() reads them before it judges, so no live drive is
  // lost. Drive 2, silent from the start of the stall, is lost all the same.
  Rig rig;
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::done);
  master.request(hal::DriveRequest::enable);
  const double zero[3] = {0.0, 0.0, 0.0};
  for (int k = 0; k < 20; ++k) {
    const hal::TimeNs t = rig.can.now();
    master.sync(t);
    CHECK(master.collect(t + 5 * kNsPerMs) == hal::BusResult::ok || k < 2);
    master.write(zero);
    master.poll(rig.can.now());
    rig.can.advance(kNsPerMs);
  }
  CHECK(master.drives().all_enabled);
  rig.schedule(2, sim::FaultSpec::Kind::silence);
  for (int ms = 0; ms < 400; ++ms) {  // the stall: the drives' time goes on, the master reads nothing
    rig.can.advance(kNsPerMs);
    rig.emulator.service(rig.can.now());
  }
  CHECK(rig.fw->pending() >= 2 * 7);  // drives 0 and 1: a heartbeat every 50 ms
  master.poll(rig.can.now());
  CHECK_EQUAL(0u, rig.fw->pending());
  CHECK_FALSE(master.drive(0).heartbeat_lost);
  CHECK_FALSE(master.drive(1).heartbeat_lost);
  CHECK(master.drive(2).heartbeat_lost);
  CHECK_EQUAL(1u, master.stats().heartbeat_timeouts);
}

// Drives enabled, then asked to quick-stop with option 6 (ramp, then stay in
// quick stop active): the state a stop timeout leaves them in.
static void run_into_quick_stop(Rig& rig, hal::canopen::CanOpenMaster& master) {
  CHECK(rig.bring_up(master) == hal::BringUp::done);
  const double zero[3] = {0.0, 0.0, 0.0};
  auto cycle = [&] {
    const hal::TimeNs t = rig.can.now();
    master.sync(t);
    master.collect(t + 5 * kNsPerMs);
    master.write(zero);
    master.poll(rig.can.now());
    rig.can.advance(kNsPerMs);
  };
  master.request(hal::DriveRequest::enable);
  for (int k = 0; k < 10; ++k) cycle();
  CHECK(master.drives().all_enabled);
  master.request(hal::DriveRequest::quick_stop);
  for (int k = 0; k < 10; ++k) cycle();
  for (int i = 0; i < 3; ++i) CHECK(rig.emulator.drive(i).state() == hal::cia402::State::quick_stop_active);
}

TEST(MasterWithEmulator, ShutDownDisablesDrivesLeftInQuickStopBeforeNmtPreOperational) {
  // Without the disable cycle (what the firmware did before): NMT
  // pre-operational leaves the drives in quick stop active.
  {
    Rig rig;
    rig.mc.quick_stop_option = hal::cia402::QuickStopOption::quick_stop_ramp_stay;
    auto master = rig.make_master();
    run_into_quick_stop(rig, master);
    master.request(hal::DriveRequest::disable);
    master.nmt_all(hal::canopen::NmtCommand::enter_pre_operational);
    rig.emulator.service(rig.can.now() + kNsPerMs);
    for (int i = 0; i < 3; ++i) {
      CHECK(rig.emulator.drive(i).nmt_state() == hal::canopen::NmtState::pre_operational);
      CHECK(rig.emulator.drive(i).state() == hal::cia402::State::quick_stop_active);
    }
  }
  Rig rig;
  rig.mc.quick_stop_option = hal::cia402::QuickStopOption::quick_stop_ramp_stay;
  auto master = rig.make_master();
  run_into_quick_stop(rig, master);
  const auto down = master.shut_down(rig.can.now() + 100 * kNsPerMs);
  rig.emulator.service(rig.can.now() + kNsPerMs);
  CHECK(down.disabled);
  CHECK_EQUAL(1, down.cycles);  // disable voltage at one SYNC: transition 12
  for (int i = 0; i < 3; ++i) {
    CHECK(rig.emulator.drive(i).state() == hal::cia402::State::switch_on_disabled);
    CHECK(rig.emulator.drive(i).brake_engaged());
    CHECK(rig.emulator.drive(i).nmt_state() == hal::canopen::NmtState::pre_operational);
  }
}

TEST(MasterWithEmulator, ShutDownEndsAtItsDeadlineWhenADriveDoesNotDisable) {
  // Drive 2's TPDOs are lost from the quick stop on, so it never reports the
  // disable (its heartbeat is not lost): the shutdown writes the disable four
  // times, waiting a quarter of its time for the TPDOs after each, then NMT anyway.
  Rig rig;
  rig.mc.quick_stop_option = hal::cia402::QuickStopOption::quick_stop_ramp_stay;
  auto master = rig.make_master();
  run_into_quick_stop(rig, master);
  rig.emulator.drive(1).set_tpdo_drop(1.0, 1);
  const hal::TimeNs t0 = rig.can.now();
  const auto down = master.shut_down(t0 + 20 * kNsPerMs);
  rig.emulator.service(rig.can.now() + kNsPerMs);
  CHECK_FALSE(down.disabled);
  CHECK_EQUAL(4, down.cycles);  // four attempts, a quarter of the time each
  CHECK(rig.can.now() - t0 >= 20 * kNsPerMs && rig.can.now() - t0 <= 22 * kNsPerMs);
  for (int i = 0; i < 3; ++i) CHECK(rig.emulator.drive(i).nmt_state() == hal::canopen::NmtState::pre_operational);
  CHECK(rig.emulator.drive(1).state() == hal::cia402::State::switch_on_disabled);  // it did disable
}

TEST(MasterWithEmulator, TheCyclicExchangeDoesNotAllocate) {
  Rig rig;
  auto master = rig.make_master();
  CHECK(rig.bring_up(master) == hal::BringUp::done);
  hal::canopen::CanOpenBus<double, 3> bus(master);
  bus.request(hal::DriveRequest::enable);
  hal::JointSample<double, 3> s;
  const Vec<double, 3> tau(1.0, 0.5, 0.1);
  osftde::test::CountAllocations count;
  for (int k = 0; k < 200; ++k) {
    const hal::TimeNs t = rig.can.now();
    bus.sync(t);
    bus.collect(s, t + 2 * kNsPerMs);
    bus.write(tau);
    if (k % 10 == 0) bus.poll(t);
    rig.can.advance(kNsPerMs);
  }
  CHECK_EQUAL(0u, count.count());
  CHECK(bus.drives().all_enabled);
  CHECK(s.valid);
}

TEST(MasterWithEmulator, TwoBusesBehindOneMasterGiveTheSameRunAsOne) {
  // Joint 1 on bus 0, joints 2-3 on bus 1 (a bus group): SYNC on both, the
  // emulator's cycle waits for both, the result is the one-bus run's.
  sim::VirtualClock clock;
  sim::VirtualCanBus can0(clock), can1(clock);
  auto* fw0 = can0.open();
  auto* fw1 = can1.open();
  auto* emu0 = can0.open();
  auto* emu1 = can1.open();
  sim::PlanarPlant<double, 3> plant{Rig::plant_config()};
  plant.reset(sim::PaperScenarioOptions{}.initial_posture);
  sim::PlantAdapter<sim::PlanarPlant<double, 3>> adapter{plant};
  const sim::RobotJointMap map = sim::robot_joint_map(sim::Robot::paper_3dof, 1, /*split=*/1);
  CHECK_EQUAL(2, sim::robot_bus_count(map));
  sim::DriveEmulator emulator;
  hal::CanIface* emu_buses[2] = {emu0, emu1};
  CHECK_TRUE(emulator.setup(adapter, map.channel.data(), map.joints, emu_buses, 2));
  for (auto* fw : {fw0, fw1}) {
    fw->set_idle_hook([](void* e, hal::TimeNs d) { static_cast<sim::DriveEmulator*>(e)->service(d); }, &emulator);
    fw->set_advance_on_timeout(true);
  }
  emulator.power_on();
  hal::canopen::MasterConfig mc = Rig::master_config(map);
  mc.buses = 2;
  mc.lean_tpdo1 = false;  // two drives per bus fit the full TPDO1 at 1 kHz
  hal::CanIface* fw_buses[2] = {fw0, fw1};
  hal::canopen::CanOpenMaster master(fw_buses, mc);
  CHECK(master.error() == hal::canopen::MasterError::none);
  const sim::BusCaseResult can = run_short_case(master, 0.3);
  const sim::BusCaseResult ref = run_short_case_in_process(map, 0.3);
  STRCMP_EQUAL("", master.error_text());
  CHECK_EQUAL(501u, can.running_cycles);
  CHECK_EQUAL(ref.paper.rows.size(), can.paper.rows.size());
  DOUBLES_EQUAL(0.0, max_row_difference(ref.paper.rows, can.paper.rows, 0, 9), 0.0);
  CHECK_EQUAL(0u, emulator.counters().incomplete_cycles);
  CHECK(master.drive(2).torque_actual != 0);  // the full TPDO1 carries torque actual
}

TEST(MasterWithEmulator, PandaFigureEightOnSevenDrivesOverTwoBusesEqualsTheInProcessRun) {
  // The Panda's joints 1-4 on bus 0, 5-7 on bus 1: at 1 kHz the four drives of
  // bus 0 do not fit 1 Mbit/s (1275 bits per cycle with the lean TPDO1), and
  // the master refuses to start; at 500 Hz they fit, and the first 1.5 s of
  // the figure eight (hold and ramp) over the buses is the in-process run
  // through the same joint map, number for number.
  const sim::RobotJointMap map = sim::robot_joint_map(sim::Robot::panda, 1, /*split=*/4);
  CHECK_EQUAL(2, sim::robot_bus_count(map));
  sim::VirtualClock clock;
  sim::VirtualCanBus can0(clock), can1(clock);
  auto* fw0 = can0.open();
  auto* fw1 = can1.open();
  auto* emu0 = can0.open();
  auto* emu1 = can1.open();
  hal::CanIface* fw_buses[2] = {fw0, fw1};
  hal::canopen::MasterConfig mc = Rig::master_config(map);
  mc.buses = 2;
  {
    hal::canopen::CanOpenMaster at_1khz(fw_buses, mc);
    CHECK(at_1khz.error() == hal::canopen::MasterError::bus_overload);
    CHECK(at_1khz.bus_utilisation(0) > 1.2);   // 1275 / 1000
    CHECK(at_1khz.bus_utilisation(1) < 1.0);   // three drives fit
  }
  sim::GaussScenarioOptions o;
  o.period = 2e-3;
  mc.period = 2 * kNsPerMs;
  sim::SpatialPlant<double, 7>::Config pc;
  pc.model = models::panda<double>();
  pc.period = o.period;
  pc.substeps = o.substeps;
  sim::SpatialPlant<double, 7> plant(pc);
  plant.reset(o.rest_posture);
  sim::PlantAdapter<sim::SpatialPlant<double, 7>> adapter{plant};
  sim::DriveEmulator emulator;
  hal::CanIface* emu_buses[2] = {emu0, emu1};
  CHECK_TRUE(emulator.setup(adapter, map.channel.data(), map.joints, emu_buses, 2));
  for (auto* fw : {fw0, fw1}) {
    fw->set_idle_hook([](void* e, hal::TimeNs d) { static_cast<sim::DriveEmulator*>(e)->service(d); }, &emulator);
    fw->set_advance_on_timeout(true);
  }
  emulator.power_on();
  hal::canopen::CanOpenMaster master(fw_buses, mc);
  STRCMP_EQUAL("", master.error_text());
  CHECK(master.bus_utilisation(0) < 0.7);  // 1275 of 2000 bits

  const sim::GaussNominalInertia nominal = sim::gauss_nominal_inertia(sim::GaussModelError::none);
  CHECK_TRUE(nominal.admissible);
  sim::BusCaseOptions b;
  b.collect_timeout = 5 * kNsPerMs;
  const double cycle_time = 4.0, end_time = 1.5;
  const sim::FigureEightBusResult can = sim::run_figure_eight_osftde_over_can(
      master, sim::GaussModelError::none, cycle_time, end_time, o, nominal, true, false, b);
  const sim::FigureEightBusResult ref = sim::run_figure_eight_osftde_joint_mapped(
      map.channel.data(), sim::GaussModelError::none, cycle_time, end_time, o, nominal, true);
  STRCMP_EQUAL("", master.error_text());
  CHECK_EQUAL(751u, can.running_cycles);
  CHECK_FALSE(can.eight.faulted);
  CHECK_EQUAL(ref.eight.rows.size(), can.eight.rows.size());
  DOUBLES_EQUAL(0.0, max_row_difference(ref.eight.rows, can.eight.rows, 0, 21), 0.0);
  CHECK_EQUAL(0u, emulator.counters().incomplete_cycles);
  // The tool moved along the path (not a run that stood still) and tracked it.
  const auto& last = can.eight.rows.back();
  CHECK(std::hypot(last[23] - can.eight.rows.front()[23], last[24] - can.eight.rows.front()[24]) > 5e-3);
  CHECK(last[28] < 2e-3);
  for (int d = 0; d < 7; ++d) CHECK(master.drive(d).state == hal::cia402::State::switch_on_disabled);
}
