// The drive emulator over the in-memory CAN bus: a test-side CANopen client,
// written with protocol.hpp's codecs, talks to EmulatedDrives that run in the
// client endpoint's idle hook (no threads, virtual time). Covers the bus
// itself, NMT, the SDO server and every abort code it sends, PDO mapping by
// the CiA 301 procedure, the CiA 402 state machine, the lock-step convention
// against the plant stepped directly, quick stop and the brake, the heartbeat
// and RPDO deadlines, fault injection, and the EDS against the dictionary.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "osftde/hal/canopen/cia402.hpp"
#include "osftde/hal/canopen/joint_map.hpp"
#include "osftde/hal/canopen/objects.hpp"
#include "osftde/hal/canopen/pdo.hpp"
#include "osftde/hal/canopen/protocol.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/planar_chain.hpp"
#include "osftde/sim/drive_emulator.hpp"
#include "osftde/sim/gauss_scenario.hpp"
#include "osftde/sim/paper_scenario.hpp"
#include "osftde/sim/planar_plant.hpp"
#include "osftde/sim/robot_joint_maps.hpp"
#include "osftde/sim/virtual_can.hpp"
#include "alloc_counter.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
namespace co = hal::canopen;
namespace cia = hal::cia402;
using hal::CanFrame;
using hal::CanResult;
using hal::kNsPerMs;
using hal::TimeNs;

namespace {

using ArmPlant = sim::PlanarPlant<double, 3>;
using PandaPlant = sim::SpatialPlant<double, 7>;
constexpr std::uint8_t kMasterNode = 100;  // the firmware's heartbeat node id

ArmPlant::Config arm_config() {
  ArmPlant::Config c;
  c.model = paper_3dof_arm<double>();
  c.period = 1e-3;
  c.substeps = 10;
  return c;
}
PandaPlant::Config panda_config() {
  PandaPlant::Config c;
  c.model = models::panda<double>();
  c.period = 1e-3;
  c.substeps = 10;
  return c;
}

// One TPDO1 (default mapping) / TPDO2 sample of a node.
struct Sample {
  bool have = false, have_velocity = false;
  std::uint16_t statusword = 0;
  std::int32_t position = 0, velocity = 0;
  std::int16_t torque = 0;
  cia::State state() const { return cia::decode_statusword(statusword); }
};

// The robot's plant, the emulator on one or two virtual buses, the client.
template <typename Plant>
struct Rig {
  static constexpr int N = Plant::N;
  sim::VirtualClock clock;
  sim::VirtualCanBus bus0{clock}, bus1{clock};
  sim::VirtualCanBus::Endpoint* client[2] = {};
  sim::VirtualCanBus::Endpoint* drives[2] = {};
  Plant plant;
  sim::PlantAdapter<Plant> adapter{plant};
  sim::DriveEmulator emulator;
  sim::RobotJointMap map;
  int buses = 1;
  bool ok = false;
  std::vector<CanFrame> log;  // every frame the client has received

  Rig(const typename Plant::Config& c, const Vec<double, N>& q0, sim::Robot robot, int split) : plant(c) {
    plant.reset(q0);
    buses = split < 0 ? 1 : 2;
    map = sim::robot_joint_map(robot, 1, split);
    sim::VirtualCanBus* vb[2] = {&bus0, &bus1};
    hal::CanIface* b[2] = {};
    for (int i = 0; i < buses; ++i) {
      client[i] = vb[i]->open();
      drives[i] = vb[i]->open();
      client[i]->set_idle_hook(&Rig::idle, this);
      b[i] = drives[i];
    }
    ok = emulator.setup(adapter, map.channel.data(), N, b, buses);
    emulator.power_on();
  }
  static void idle(void* context, TimeNs) {
    Rig* r = static_cast<Rig*>(context);
    r->emulator.service(r->clock.now());
  }

  const co::JointChannel& ch(int j) const { return map.channel[static_cast<std::size_t>(j)]; }
  std::uint8_t node(int j) const { return ch(j).node; }
  sim::VirtualCanBus::Endpoint& client_of(int j) { return *client[ch(j).bus]; }
  sim::EmulatedDrive& drive(int j) { return emulator.drive(j); }

  // Everything the emulator has to say now.
  std::vector<CanFrame> drain() {
    std::vector<CanFrame> out;
    CanFrame f;
    for (int b = 0; b < buses; ++b)
      while (client[b]->receive(f, clock.now()) == CanResult::ok) {
        out.push_back(f);
        log.push_back(f);
      }
    return out;
  }
  void send_all(const CanFrame& f) {
    for (int b = 0; b < buses; ++b) client[b]->send(f, 0);
  }
  std::vector<CanFrame> nmt(co::NmtCommand c, std::uint8_t n = 0) {
    send_all(co::encode_nmt({c, n}));
    return drain();
  }

  // ---- SDO client
  bool sdo(int j, const co::SdoMessage& req, co::SdoMessage& reply) {
    client_of(j).send(co::encode_sdo(req, node(j)), 0);
    return sdo_reply(j, reply);
  }
  bool sdo_raw(int j, const CanFrame& f, co::SdoMessage& reply) {
    client_of(j).send(f, 0);
    return sdo_reply(j, reply);
  }
  bool sdo_reply(int j, co::SdoMessage& reply) {
    for (const CanFrame& f : drain()) {
      co::SdoMessage m;
      std::uint8_t n = 0;
      if (co::decode_sdo(f, true, m, n) && n == node(j)) {
        reply = m;
        return true;
      }
    }
    return false;
  }
  // 0 or the abort code; fails the test when the drive does not answer.
  std::uint32_t write(int j, std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    co::SdoMessage req{co::SdoKind::download_request, index, sub, value, size}, reply;
    if (!sdo(j, req, reply)) FAIL("no SDO reply");
    if (reply.kind == co::SdoKind::abort) return reply.value;
    CHECK(reply.kind == co::SdoKind::download_response);
    LONGS_EQUAL(index, reply.index);
    LONGS_EQUAL(sub, reply.subindex);
    return 0;
  }
  std::uint32_t read(int j, std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t* size = nullptr) {
    co::SdoMessage req{co::SdoKind::upload_request, index, sub, 0, 0}, reply;
    if (!sdo(j, req, reply)) FAIL("no SDO reply");
    if (reply.kind == co::SdoKind::abort) return reply.value;
    CHECK(reply.kind == co::SdoKind::upload_response);
    value = reply.value;
    if (size != nullptr) *size = reply.size;
    return 0;
  }
  std::uint32_t value_of(int j, std::uint16_t index, std::uint8_t sub) {
    std::uint32_t v = 0;
    UNSIGNED_LONGS_EQUAL(0, read(j, index, sub, v));
    return v;
  }

  // ---- Cyclic exchange, as the firmware's cycle: RPDOs, then SYNC on every bus.
  void rpdo(int j, std::uint16_t cw, std::int16_t torque) {
    const std::uint32_t v[2] = {cw, static_cast<std::uint16_t>(torque)};
    client_of(j).send(co::pack_pdo(co::kRpdo1, co::cob_id(co::Function::rpdo1, node(j)), v), 0);
  }
  std::vector<CanFrame> sync() {
    clock.advance(kNsPerMs);
    for (int b = 0; b < buses; ++b) client[b]->send(co::encode_sync(), 0);
    return drain();
  }
  std::vector<CanFrame> cycle(std::uint16_t cw, const std::int16_t* torque = nullptr) {
    for (int j = 0; j < N; ++j) rpdo(j, cw, torque != nullptr ? torque[j] : 0);
    return sync();
  }
  Sample sample(const std::vector<CanFrame>& frames, int j) const {
    Sample s;
    for (const CanFrame& f : frames) {
      if (f.id == co::cob_id(co::Function::tpdo1, node(j)) && f.dlc == 8) {
        s.have = true;
        s.statusword = static_cast<std::uint16_t>(co::get_le(f, 0, 2));
        s.position = static_cast<std::int32_t>(co::get_le(f, 2, 4));
        s.torque = static_cast<std::int16_t>(co::get_le(f, 6, 2));
      }
      if (f.id == co::cob_id(co::Function::tpdo2, node(j)) && f.dlc == 4) {
        s.have_velocity = true;
        s.velocity = static_cast<std::int32_t>(co::get_le(f, 0, 4));
      }
    }
    return s;
  }
  std::vector<co::Emergency> emcys(const std::vector<CanFrame>& frames, int j) const {
    std::vector<co::Emergency> out;
    for (const CanFrame& f : frames) {
      co::Emergency e;
      if (co::decode_emcy(f, e) && e.node == node(j)) out.push_back(e);
    }
    return out;
  }
  int count_id(const std::vector<CanFrame>& frames, std::uint32_t id) const {
    return static_cast<int>(std::count_if(frames.begin(), frames.end(), [id](const CanFrame& f) { return f.id == id; }));
  }

  // Mode 10 on every drive, NMT start, 0x06 / 0x07 / 0x0F: operation enabled.
  std::vector<CanFrame> enable() {
    for (int j = 0; j < N; ++j) UNSIGNED_LONGS_EQUAL(0, write(j, co::od::modes_of_operation, 0, 10, 1));
    nmt(co::NmtCommand::start);
    cycle(cia::cw::cmd_shutdown);
    cycle(cia::cw::cmd_switch_on);
    return cycle(cia::cw::cmd_enable_operation);
  }
};

struct ArmRig : Rig<ArmPlant> {
  ArmRig() : Rig(arm_config(), sim::PaperScenarioOptions{}.initial_posture, sim::Robot::paper_3dof, -1) {}
  // The gravity torque at the measured posture plus `extra`, as per mille.
  void hold(const std::vector<CanFrame>& frames, std::int16_t* pm, double extra0 = 0.0) const {
    Vec<double, 3> q;
    for (int j = 0; j < 3; ++j) q(j) = co::joint_position(ch(j), sample(frames, j).position);
    PlanarKinematics<double, 3> kin;
    forward_kinematics(plant.config().model, q, kin);
    const Vec<double, 3> g = gravity_torque(plant.config().model, kin);
    for (int j = 0; j < 3; ++j) pm[j] = co::torque_per_mille(ch(j), g(j) + (j == 0 ? extra0 : 0.0));
  }
};

double rad_per_s(const co::JointChannel& c, std::int32_t counts_per_s) { return co::joint_velocity(c, counts_per_s); }

// ---- SDO frames written out byte by byte (CiA 301 7.2.4.3) -------------
// Byte 0: the command specifier in bits 7..5; an initiate has e in bit 1 and
// s in bit 0 (n in bits 3..2 when expedited); a segment has t in bit 4, n
// (bytes without data) in bits 3..1, c (last) in bit 0.

// Sends the 8 bytes to node j's SDO server (0x600 + node) and returns its one answer (0x580 + node).
CanFrame sdo_exchange(ArmRig& r, int j, std::initializer_list<int> bytes) {
  CanFrame f;
  f.id = co::cob_id(co::Function::sdo_rx, r.node(j));
  f.dlc = 8;
  std::size_t i = 0;
  for (int b : bytes) f.data[i++] = static_cast<std::uint8_t>(b);
  r.client_of(j).send(f, 0);
  CanFrame answer;
  int answers = 0;
  for (const CanFrame& g : r.drain())
    if (g.id == co::cob_id(co::Function::sdo_tx, r.node(j))) {
      answer = g;
      ++answers;
    }
  LONGS_EQUAL_TEXT(1, answers, "one SDO answer per request");
  return answer;
}

void check_sdo_bytes(const CanFrame& f, std::initializer_list<int> bytes) {
  LONGS_EQUAL(8, f.dlc);
  std::size_t i = 0;
  for (int b : bytes) {
    char where[32];
    std::snprintf(where, sizeof where, "byte %d", static_cast<int>(i));
    LONGS_EQUAL_TEXT(b, f.data[i], where);
    ++i;
  }
}

std::string text_of(const sim::EmulatedDrive& d, std::uint16_t index) {
  char buf[sim::kMaxTextBytes];
  const int n = d.read_text(index, 0, buf, sizeof buf);
  return n < 0 ? std::string("(not a string)") : std::string(buf, static_cast<std::size_t>(n));
}

}  // namespace

// ---- The virtual bus ----------------------------------------------------

TEST_GROUP(VirtualCanBus){};

TEST(VirtualCanBus, DeliversToEveryOtherEndpointInFifoOrder) {
  sim::VirtualCanBus bus;
  auto* a = bus.open();
  auto* b = bus.open();
  auto* c = bus.open();
  for (std::uint32_t id = 1; id <= 3; ++id) {
    CanFrame f;
    f.id = id;
    f.dlc = 1;
    f.data[0] = static_cast<std::uint8_t>(id);
    CHECK(a->send(f, 0) == CanResult::ok);
  }
  LONGS_EQUAL(0, a->pending());  // not back to the sender
  for (auto* e : {b, c}) {
    CanFrame f;
    for (std::uint32_t id = 1; id <= 3; ++id) {
      CHECK(e->receive(f, 0) == CanResult::ok);
      UNSIGNED_LONGS_EQUAL(id, f.id);
    }
    CHECK(e->receive(f, 0) == CanResult::timeout);
    UNSIGNED_LONGS_EQUAL(3, e->stats().rx_frames);
    UNSIGNED_LONGS_EQUAL(1, e->stats().rx_timeouts);
  }
  UNSIGNED_LONGS_EQUAL(3, a->stats().tx_frames);
  CanFrame bad;
  bad.id = 0x800;  // not an 11-bit identifier
  CHECK(a->send(bad, 0) == CanResult::error);
}

TEST(VirtualCanBus, FiltersAndAFullRingDropAndCount) {
  sim::VirtualCanBus bus;
  auto* tx = bus.open();
  auto* rx = bus.open();
  const hal::CanFilter only_0x181{0x181, 0x7FF};
  CHECK(rx->set_filters(&only_0x181, 1));
  CanFrame f;
  f.id = 0x182;
  tx->send(f, 0);
  LONGS_EQUAL(0, rx->pending());
  f.id = 0x181;
  for (std::size_t i = 0; i < sim::VirtualCanBus::kRingCapacity + 5; ++i) tx->send(f, 0);
  LONGS_EQUAL(sim::VirtualCanBus::kRingCapacity, rx->pending());
  UNSIGNED_LONGS_EQUAL(5, rx->stats().rx_dropped);
  CHECK(rx->set_filters(nullptr, 0));  // receives nothing
  while (rx->receive(f, 0) == CanResult::ok) {
  }
  tx->send(f, 0);
  LONGS_EQUAL(0, rx->pending());
}

TEST(VirtualCanBus, IdleHookRunsOnAnEmptyRingAndTimeoutMovesTheClockOnlyWhenAsked) {
  sim::VirtualCanBus bus(5 * kNsPerMs);
  auto* a = bus.open();
  auto* b = bus.open();
  struct Ctx {
    sim::VirtualCanBus::Endpoint* peer;
    int calls = 0;
  } ctx{b};
  a->set_idle_hook(
      [](void* p, TimeNs) {
        Ctx* c = static_cast<Ctx*>(p);
        ++c->calls;
        CanFrame f;
        f.id = 0x77;
        if (c->calls == 1) c->peer->send(f, 0);  // the "emulator" answers once
      },
      &ctx);
  CanFrame f;
  CHECK(a->receive(f, 6 * kNsPerMs) == CanResult::ok);
  UNSIGNED_LONGS_EQUAL(0x77, f.id);
  CHECK(f.stamp == 5 * kNsPerMs);
  CHECK(a->receive(f, 6 * kNsPerMs) == CanResult::timeout);
  LONGS_EQUAL(2, ctx.calls);
  CHECK(bus.now() == 5 * kNsPerMs);
  a->set_advance_on_timeout(true);
  CHECK(a->receive(f, 6 * kNsPerMs) == CanResult::timeout);
  CHECK(bus.now() == 6 * kNsPerMs);
  a->set_bus_off(true);
  CHECK(a->send(f, 0) == CanResult::bus_off);
  CHECK(a->state() == hal::CanBusState::bus_off);
}

// ---- The drive: NMT, SDO, PDO mapping ---------------------------------

TEST_GROUP(EmulatedDrive){};

TEST(EmulatedDrive, BootsWithABootUpMessageThenPreOperationalHeartbeats) {
  ArmRig r;
  CHECK(r.ok);
  const std::vector<CanFrame> boot = r.drain();
  for (int j = 0; j < 3; ++j) {
    LONGS_EQUAL(1, r.count_id(boot, co::cob_id(co::Function::heartbeat, r.node(j))));
    co::Heartbeat hb;
    for (const CanFrame& f : boot)
      if (co::decode_heartbeat(f, hb) && hb.node == r.node(j)) CHECK(hb.state == co::NmtState::boot_up);
    CHECK(r.drive(j).nmt_state() == co::NmtState::pre_operational);
    CHECK(r.drive(j).state() == cia::State::switch_on_disabled);
  }
  // No producer time by default: nothing more.
  r.clock.advance(500 * kNsPerMs);
  CHECK(r.drain().empty());
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::producer_heartbeat_time, 0, 10, 2));
  std::vector<CanFrame> beats;
  for (int ms = 0; ms < 35; ++ms) {  // the firmware's loop would call in every millisecond
    r.clock.advance(kNsPerMs);
    for (const CanFrame& f : r.drain()) beats.push_back(f);
  }
  const std::uint32_t id = co::cob_id(co::Function::heartbeat, r.node(0));
  LONGS_EQUAL(3, r.count_id(beats, id));  // at +10, +20, +30 ms after the write
  for (const CanFrame& f : beats) {
    co::Heartbeat hb;
    CHECK(co::decode_heartbeat(f, hb));
    CHECK(hb.state == co::NmtState::pre_operational);
    LONGS_EQUAL(r.node(0), hb.node);
  }
  LONGS_EQUAL(0, r.count_id(beats, co::cob_id(co::Function::heartbeat, r.node(1))));
}

TEST(EmulatedDrive, SdoReadsTheDeviceTypeAndTheJointMap) {
  ArmRig r;
  r.drain();
  std::uint32_t v = 0;
  std::uint8_t size = 0;
  UNSIGNED_LONGS_EQUAL(0, r.read(0, co::od::device_type, 0, v, &size));
  UNSIGNED_LONGS_EQUAL(co::kDeviceTypeServoDrive, v);
  LONGS_EQUAL(4, size);
  UNSIGNED_LONGS_EQUAL(co::kSupportsCst, r.value_of(0, co::od::supported_drive_modes, 0));
  // The joint map, as the master can check it at bring-up.
  UNSIGNED_LONGS_EQUAL(100, r.value_of(0, co::od::rated_torque, 0));  // 0.1 N m = 100 mN m
  UNSIGNED_LONGS_EQUAL(50, r.value_of(1, co::od::rated_torque, 0));
  UNSIGNED_LONGS_EQUAL(3000, r.value_of(0, co::od::max_torque, 0));
  UNSIGNED_LONGS_EQUAL(2000, r.value_of(2, co::od::max_torque, 0));
  UNSIGNED_LONGS_EQUAL(1u << 17, r.value_of(2, co::od::encoder_increments, 1));
  UNSIGNED_LONGS_EQUAL(0x181, r.value_of(0, co::od::tpdo_communication, 1));
  UNSIGNED_LONGS_EQUAL(0x283, r.value_of(2, co::od::tpdo_communication + 1, 1));
  UNSIGNED_LONGS_EQUAL(0xFD, r.value_of(0, co::od::interpolation_time_period, 2));  // INTEGER8 -3: 1 ms
  UNSIGNED_LONGS_EQUAL(0, r.emulator.counters().sdo_aborts);
}

TEST(EmulatedDrive, SdoAbortsWithTheRightCode) {
  ArmRig r;
  r.drain();
  namespace ab = co::sdo_abort;
  std::uint32_t v = 0;
  // No object, no sub-index.
  UNSIGNED_LONGS_EQUAL(ab::no_object, r.read(0, 0x1234, 0, v));
  UNSIGNED_LONGS_EQUAL(ab::no_object, r.write(0, 0x1234, 0, 1, 1));
  UNSIGNED_LONGS_EQUAL(ab::no_subindex, r.read(0, co::od::identity, 5, v));
  UNSIGNED_LONGS_EQUAL(ab::no_subindex, r.write(0, co::od::rpdo_communication, 3, 1, 1));
  // Read only, write only.
  UNSIGNED_LONGS_EQUAL(ab::read_only, r.write(0, co::od::statusword, 0, 0x27, 2));
  UNSIGNED_LONGS_EQUAL(ab::read_only, r.write(0, co::od::device_type, 0, 1, 4));
  UNSIGNED_LONGS_EQUAL(ab::write_only, r.read(0, sim::kFaultInjectionObject, 0, v));
  // Size indicated and not the type's.
  UNSIGNED_LONGS_EQUAL(ab::length_mismatch, r.write(0, co::od::modes_of_operation, 0, 10, 2));
  UNSIGNED_LONGS_EQUAL(ab::length_mismatch, r.write(0, co::od::producer_heartbeat_time, 0, 10, 4));
  // Value range.
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::modes_of_operation, 0, 5, 1));
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::modes_of_operation, 0, 8, 1));  // csp: not supported
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::quick_stop_option, 0, 9, 2));
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::abort_connection_option, 0, 4, 2));
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::abort_connection_option, 0, 0xFFFF, 2));  // -1
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::max_torque, 0, 3001, 2));  // above the drive's limit
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::tpdo_communication, 2, 0, 1));
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::rpdo_communication, 2, 254, 1));
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::consumer_heartbeat_time, 1, 200u << 16 | 50, 4));
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, sim::kFaultInjectionObject, 0, 0, 2));
  // A valid PDO's COB-ID cannot change; 29-bit identifiers are not supported.
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::tpdo_communication, 1, 0x190, 4));
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::tpdo_communication, 1, co::kPdoCobIdInvalid | 1u << 29 | 0x181, 4));
  // Nor can a PDO take a restricted identifier (CiA 301 7.3.5), not even while disabled: NMT, the
  // SDO channels, heartbeats; a free one is taken.
  for (std::uint32_t id : {0x000u, 0x07Fu, 0x101u, 0x180u, 0x581u, 0x601u + r.node(0), 0x6E0u, 0x701u, 0x7FFu})
    UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::rpdo_communication, 1, co::kPdoCobIdInvalid | id, 4));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::rpdo_communication, 1, co::kPdoCobIdInvalid | 0x080u, 4));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::rpdo_communication, 1, co::kPdoCobIdInvalid | 0x6DFu, 4));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::rpdo_communication, 1, 0x200u + r.node(0), 4));
  // The mapping of a valid PDO cannot change.
  UNSIGNED_LONGS_EQUAL(ab::device_state, r.write(0, co::od::tpdo_mapping, 0, 0, 1));
  UNSIGNED_LONGS_EQUAL(ab::device_state, r.write(0, co::od::tpdo_mapping, 1, co::map_entry(0x6041, 0, 16), 4));
  // Segments without a transfer open, block transfers, unknown commands.
  const std::uint8_t commands[] = {0x00 /* download segment */, 0x60 /* upload segment */, 0xA0 /* block upload */,
                                   0xC2 /* block download */, 0xE0 /* reserved */, 0x41 /* upload with reserved bits */};
  {  // A segmented download of the 2-byte controlword that indicates 0 bytes (bytes 4..7).
    CanFrame f;
    f.id = co::cob_id(co::Function::sdo_rx, r.node(0));
    f.dlc = 8;
    f.data[0] = 0x21;
    co::put_le(f, 1, 2, co::od::controlword);
    co::SdoMessage reply;
    CHECK(r.sdo_raw(0, f, reply));
    CHECK(reply.kind == co::SdoKind::abort);
    UNSIGNED_LONGS_EQUAL(ab::length_mismatch, reply.value);
    LONGS_EQUAL(co::od::controlword, reply.index);
  }
  for (std::uint8_t cmd : commands) {
    CanFrame f;
    f.id = co::cob_id(co::Function::sdo_rx, r.node(0));
    f.dlc = 8;
    f.data[0] = cmd;
    co::put_le(f, 1, 2, co::od::controlword);
    co::SdoMessage reply;
    CHECK(r.sdo_raw(0, f, reply));
    CHECK(reply.kind == co::SdoKind::abort);
    UNSIGNED_LONGS_EQUAL_TEXT(ab::command_invalid, reply.value, "segmented/block/unknown command");
    LONGS_EQUAL(co::od::controlword, reply.index);
  }
  // A request cut short (DLC below 8) is aborted; the abort echoes only the bytes that were sent.
  for (std::uint8_t dlc : {0, 2, 3, 4, 7}) {
    CanFrame f;
    f.id = co::cob_id(co::Function::sdo_rx, r.node(0));
    f.dlc = dlc;
    f.data = {0x40, 0x41, 0x60, 0x05, 0, 0, 0, 0};  // upload 0x6041:05, all 8 bytes in the buffer
    co::SdoMessage reply;
    CHECK(r.sdo_raw(0, f, reply));
    CHECK(reply.kind == co::SdoKind::abort);
    UNSIGNED_LONGS_EQUAL(ab::command_invalid, reply.value);
    LONGS_EQUAL(dlc >= 3 ? 0x6041 : 0, reply.index);
    LONGS_EQUAL(dlc >= 4 ? 5 : 0, reply.subindex);
  }
  // A client abort gets no answer.
  co::SdoMessage client_abort{co::SdoKind::abort, co::od::controlword, 0, ab::general, 0}, reply;
  CHECK_FALSE(r.sdo(0, client_abort, reply));

  // Nothing was written by any of these.
  UNSIGNED_LONGS_EQUAL(0, r.value_of(0, co::od::modes_of_operation, 0));
  UNSIGNED_LONGS_EQUAL(2, r.value_of(0, co::od::quick_stop_option, 0));
  UNSIGNED_LONGS_EQUAL(1, r.value_of(0, co::od::abort_connection_option, 0));
  UNSIGNED_LONGS_EQUAL(3000, r.value_of(0, co::od::max_torque, 0));
  UNSIGNED_LONGS_EQUAL(0x181, r.value_of(0, co::od::tpdo_communication, 1));
  UNSIGNED_LONGS_EQUAL(3, r.value_of(0, co::od::tpdo_mapping, 0));
  CHECK(r.drive(0).state() == cia::State::switch_on_disabled);
  UNSIGNED_LONGS_EQUAL(0, r.drive(0).counters().faults_injected);
  UNSIGNED_LONGS_EQUAL(0x201, r.value_of(0, co::od::rpdo_communication, 1));  // valid again, as it was
  UNSIGNED_LONGS_EQUAL(44, r.emulator.counters().sdo_aborts);  // every abort above, the 5 short requests too
}

TEST(EmulatedDrive, SegmentedUploadOfTheDeviceNameAsInCia301) {
  ArmRig r;
  r.drain();
  // Initiate upload 0x1008:00: 40 08 10 00 00 00 00 00. The answer: scs 2, e 0, s 1 (0x41), the
  // multiplexer, the size 12 in bytes 4..7 ("OSFTDE drive": 12 characters, more than 4: segmented).
  check_sdo_bytes(sdo_exchange(r, 0, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}), {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0});
  // Upload segment t = 0 (ccs 3: 0x60): 7 bytes, t 0, n 0, c 0: 0x00.
  check_sdo_bytes(sdo_exchange(r, 0, {0x60, 0, 0, 0, 0, 0, 0, 0}), {0x00, 'O', 'S', 'F', 'T', 'D', 'E', ' '});
  // t = 1 (0x70): the last 5 bytes, t 1, n 2 (bytes 6 and 7 carry no data), c 1: 0x10 | 2 << 1 | 1 = 0x15.
  check_sdo_bytes(sdo_exchange(r, 0, {0x70, 0, 0, 0, 0, 0, 0, 0}), {0x15, 'd', 'r', 'i', 'v', 'e', 0, 0});
  // The transfer is over: another segment request is no command the server can take.
  check_sdo_bytes(sdo_exchange(r, 0, {0x60, 0, 0, 0, 0, 0, 0, 0}), {0x80, 0, 0, 0, 0x01, 0x00, 0x04, 0x05});
  // 0x1009 (8 bytes: 7 + 1, n 6: 0x10 | 6 << 1 | 1 = 0x1D) and 0x100A the same way.
  check_sdo_bytes(sdo_exchange(r, 0, {0x40, 0x09, 0x10, 0x00, 0, 0, 0, 0}), {0x41, 0x09, 0x10, 0x00, 0x08, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 0, {0x60, 0, 0, 0, 0, 0, 0, 0}), {0x00, 'e', 'm', 'u', 'l', 'a', 't', 'e'});
  check_sdo_bytes(sdo_exchange(r, 0, {0x70, 0, 0, 0, 0, 0, 0, 0}), {0x1D, 'd', 0, 0, 0, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 0, {0x40, 0x0A, 0x10, 0x00, 0, 0, 0, 0}), {0x41, 0x0A, 0x10, 0x00, 12, 0, 0, 0});
  // The strings are constant: a download is refused (0x06010002), expedited or segmented.
  check_sdo_bytes(sdo_exchange(r, 0, {0x23, 0x08, 0x10, 0x00, 'a', 'b', 'c', 'd'}), {0x80, 0x08, 0x10, 0x00, 0x02, 0x00, 0x01, 0x06});
  check_sdo_bytes(sdo_exchange(r, 0, {0x21, 0x08, 0x10, 0x00, 12, 0, 0, 0}), {0x80, 0x08, 0x10, 0x00, 0x02, 0x00, 0x01, 0x06});
}

TEST(EmulatedDrive, SegmentedDownloadOfNineBytesAsInCia301) {
  ArmRig r;
  r.drain();
  STRCMP_EQUAL("joint", text_of(r.drive(1), sim::kJointLabelObject).c_str());
  // Initiate download 0x2001:00 of 9 bytes: ccs 1, e 0, s 1 (0x21), the size in bytes 4..7.
  // The answer: scs 3 (0x60) and the multiplexer.
  check_sdo_bytes(sdo_exchange(r, 1, {0x21, 0x01, 0x20, 0x00, 0x09, 0, 0, 0}), {0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0});
  // Segment 1: ccs 0, t 0, n 0, c 0 (0x00) and 7 bytes; confirmed scs 1, t 0: 0x20.
  check_sdo_bytes(sdo_exchange(r, 1, {0x00, 's', 'h', 'o', 'u', 'l', 'd', 'e'}), {0x20, 0, 0, 0, 0, 0, 0, 0});
  // Segment 2, the last: t 1, n 5 (2 data bytes), c 1: 0x10 | 5 << 1 | 1 = 0x1B; confirmed 0x30.
  STRCMP_EQUAL("joint", text_of(r.drive(1), sim::kJointLabelObject).c_str());  // written at the last segment
  check_sdo_bytes(sdo_exchange(r, 1, {0x1B, 'r', '1', 0, 0, 0, 0, 0}), {0x30, 0, 0, 0, 0, 0, 0, 0});
  STRCMP_EQUAL("shoulder1", text_of(r.drive(1), sim::kJointLabelObject).c_str());
  STRCMP_EQUAL("joint", text_of(r.drive(0), sim::kJointLabelObject).c_str());  // the other drives: untouched
  // Read back: 9 bytes in two segments, the last with n 5.
  check_sdo_bytes(sdo_exchange(r, 1, {0x40, 0x01, 0x20, 0x00, 0, 0, 0, 0}), {0x41, 0x01, 0x20, 0x00, 0x09, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 1, {0x60, 0, 0, 0, 0, 0, 0, 0}), {0x00, 's', 'h', 'o', 'u', 'l', 'd', 'e'});
  check_sdo_bytes(sdo_exchange(r, 1, {0x70, 0, 0, 0, 0, 0, 0, 0}), {0x1B, 'r', '1', 0, 0, 0, 0, 0});
  // A string of up to 4 bytes goes expedited both ways: download 0x27 (ccs 1, n 1: 3 bytes, e 1, s 1),
  // upload answered 0x47 (scs 2, n 1, e 1, s 1).
  check_sdo_bytes(sdo_exchange(r, 1, {0x27, 0x01, 0x20, 0x00, 'a', 'b', 'c', 0}), {0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 1, {0x40, 0x01, 0x20, 0x00, 0, 0, 0, 0}), {0x47, 0x01, 0x20, 0x00, 'a', 'b', 'c', 0});
  // Longer than the string can hold (32 bytes): 0x06070012 at the initiate, the label as it was.
  check_sdo_bytes(sdo_exchange(r, 1, {0x21, 0x01, 0x20, 0x00, 33, 0, 0, 0}), {0x80, 0x01, 0x20, 0x00, 0x12, 0x00, 0x07, 0x06});
  // A size indicated and then not sent: 0x06070010 at the last segment, nothing written.
  check_sdo_bytes(sdo_exchange(r, 1, {0x21, 0x01, 0x20, 0x00, 9, 0, 0, 0}), {0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 1, {0x03, 'x', 'y', 'z', 0, 0, 0, 0}), {0x80, 0x01, 0x20, 0x00, 0x10, 0x00, 0x07, 0x06});
  STRCMP_EQUAL("abc", text_of(r.drive(1), sim::kJointLabelObject).c_str());
  // A fixed-size object may be downloaded in segments too: 0x6072 = 1500 (2 bytes), the checks as expedited.
  check_sdo_bytes(sdo_exchange(r, 1, {0x21, 0x72, 0x60, 0x00, 2, 0, 0, 0}), {0x60, 0x72, 0x60, 0x00, 0, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 1, {0x0B, 0xDC, 0x05, 0, 0, 0, 0, 0}), {0x20, 0, 0, 0, 0, 0, 0, 0});
  UNSIGNED_LONGS_EQUAL(1500, r.value_of(1, co::od::max_torque, 0));
  check_sdo_bytes(sdo_exchange(r, 1, {0x21, 0x72, 0x60, 0x00, 2, 0, 0, 0}), {0x60, 0x72, 0x60, 0x00, 0, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 1, {0x0B, 0xFF, 0xFF, 0, 0, 0, 0, 0}), {0x80, 0x72, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06});
  UNSIGNED_LONGS_EQUAL(1500, r.value_of(1, co::od::max_torque, 0));
}

TEST(EmulatedDrive, ASegmentWhoseToggleBitDidNotAlternateIsAborted) {
  ArmRig r;
  r.drain();
  // Upload: the first segment request must have t = 0; t = 1 is aborted with 0x05030000 ("toggle
  // bit not alternated"): 80, the transfer's multiplexer 08 10 00, the code little endian 00 00 03 05.
  check_sdo_bytes(sdo_exchange(r, 0, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}), {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 0, {0x70, 0, 0, 0, 0, 0, 0, 0}), {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05});
  // The same after a good first segment: t = 0 twice.
  check_sdo_bytes(sdo_exchange(r, 0, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}), {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 0, {0x60, 0, 0, 0, 0, 0, 0, 0}), {0x00, 'O', 'S', 'F', 'T', 'D', 'E', ' '});
  check_sdo_bytes(sdo_exchange(r, 0, {0x60, 0, 0, 0, 0, 0, 0, 0}), {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05});
  // The abort ended the transfer: the next segment request has none to belong to.
  check_sdo_bytes(sdo_exchange(r, 0, {0x70, 0, 0, 0, 0, 0, 0, 0}), {0x80, 0, 0, 0, 0x01, 0x00, 0x04, 0x05});
  // Download: segment 1 with t = 0, then t = 0 again: aborted, nothing written.
  check_sdo_bytes(sdo_exchange(r, 0, {0x21, 0x01, 0x20, 0x00, 0x09, 0, 0, 0}), {0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 0, {0x00, 's', 'h', 'o', 'u', 'l', 'd', 'e'}), {0x20, 0, 0, 0, 0, 0, 0, 0});
  check_sdo_bytes(sdo_exchange(r, 0, {0x0B, 'r', '1', 0, 0, 0, 0, 0}), {0x80, 0x01, 0x20, 0x00, 0x00, 0x00, 0x03, 0x05});
  STRCMP_EQUAL("joint", text_of(r.drive(0), sim::kJointLabelObject).c_str());
  // A client abort (80 ... on 0x600 + node) ends a transfer without an answer.
  check_sdo_bytes(sdo_exchange(r, 0, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}), {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0});
  co::SdoMessage client_abort{co::SdoKind::abort, 0x1008, 0, co::sdo_abort::timeout, 0}, reply;
  CHECK_FALSE(r.sdo(0, client_abort, reply));
  check_sdo_bytes(sdo_exchange(r, 0, {0x60, 0, 0, 0, 0, 0, 0, 0}), {0x80, 0, 0, 0, 0x01, 0x00, 0x04, 0x05});
  UNSIGNED_LONGS_EQUAL(5, r.drive(0).counters().sdo_aborts);
}

TEST(EmulatedDrive, RejectedMappingsAbortAndLeaveTheMappingAsItWas) {
  ArmRig r;
  r.drain();
  namespace ab = co::sdo_abort;
  // The procedure's first steps: disable TPDO1, sub-index 0 = 0.
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::tpdo_communication, 1, co::kPdoCobIdInvalid | 0x181, 4));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::tpdo_mapping, 0, 0, 1));
  // Entries: not in the dictionary, not mappable, wrong length, write only.
  UNSIGNED_LONGS_EQUAL(ab::not_mappable, r.write(0, co::od::tpdo_mapping, 1, co::map_entry(0x6099, 0, 32), 4));
  UNSIGNED_LONGS_EQUAL(ab::not_mappable, r.write(0, co::od::tpdo_mapping, 1, co::map_entry(co::od::rated_torque, 0, 32), 4));
  UNSIGNED_LONGS_EQUAL(ab::not_mappable, r.write(0, co::od::tpdo_mapping, 1, co::map_entry(co::od::position_actual, 0, 16), 4));
  UNSIGNED_LONGS_EQUAL(ab::not_mappable, r.write(0, co::od::tpdo_mapping, 1, co::map_entry(sim::kFaultInjectionObject, 0, 16), 4));
  // A read-only object cannot be received.
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::rpdo_communication, 1, co::kPdoCobIdInvalid | 0x201, 4));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::rpdo_mapping, 0, 0, 1));
  UNSIGNED_LONGS_EQUAL(ab::not_mappable, r.write(0, co::od::rpdo_mapping, 1, co::map_entry(co::od::statusword, 0, 16), 4));
  // Entries only while sub-index 0 is 0.
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::tpdo_mapping, 1, co::map_entry(co::od::position_actual, 0, 32), 4));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::tpdo_mapping, 2, co::map_entry(co::od::velocity_actual, 0, 32), 4));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::tpdo_mapping, 3, co::map_entry(co::od::torque_actual, 0, 16), 4));
  // 32 + 32 + 16 bits > 64; more than 8 entries.
  UNSIGNED_LONGS_EQUAL(ab::pdo_too_long, r.write(0, co::od::tpdo_mapping, 0, 3, 1));
  UNSIGNED_LONGS_EQUAL(ab::value_range, r.write(0, co::od::tpdo_mapping, 0, 9, 1));
  UNSIGNED_LONGS_EQUAL(0, r.value_of(0, co::od::tpdo_mapping, 0));
  // sub0 = 2 is fine; then an entry cannot change.
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::tpdo_mapping, 0, 2, 1));
  UNSIGNED_LONGS_EQUAL(ab::device_state, r.write(0, co::od::tpdo_mapping, 1, co::map_entry(co::od::statusword, 0, 16), 4));
  UNSIGNED_LONGS_EQUAL(co::map_entry(co::od::position_actual, 0, 32), r.value_of(0, co::od::tpdo_mapping, 1));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::tpdo_communication, 1, 0x181, 4));
  // The TPDO now carries exactly the accepted mapping: position + velocity.
  r.nmt(co::NmtCommand::start);
  const std::vector<CanFrame> frames = r.sync();
  bool seen = false;
  for (const CanFrame& f : frames)
    if (f.id == 0x181) {
      seen = true;
      LONGS_EQUAL(8, f.dlc);
      LONGS_EQUAL(co::position_counts(r.ch(0), r.plant.q()(0)), static_cast<std::int32_t>(co::get_le(f, 0, 4)));
    }
  CHECK(seen);
}

TEST(EmulatedDrive, PdoRemappingByTheCia301Procedure) {
  ArmRig r;
  r.drain();
  for (int j = 0; j < 3; ++j) {
    const std::uint32_t n = r.node(j);
    // TPDO1: statusword, mode display (8 bits), position: 7 bytes, every 2nd SYNC.
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_communication, 1, co::kPdoCobIdInvalid | (0x180 + n), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping, 0, 0, 1));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping, 1, co::map_entry(co::od::statusword, 0, 16), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping, 2, co::map_entry(co::od::modes_of_operation_display, 0, 8), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping, 3, co::map_entry(co::od::position_actual, 0, 32), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping, 0, 3, 1));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_communication, 2, 2, 1));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_communication, 1, 0x180 + n, 4));
    // TPDO2: error register + velocity, 5 bytes.
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_communication + 1, 1, co::kPdoCobIdInvalid | (0x280 + n), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping + 1, 0, 0, 1));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping + 1, 1, co::map_entry(co::od::error_register, 0, 8), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping + 1, 2, co::map_entry(co::od::velocity_actual, 0, 32), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_mapping + 1, 0, 2, 1));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::tpdo_communication + 1, 1, 0x280 + n, 4));
    // RPDO1 on a new COB-ID, target torque first, then the controlword.
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::rpdo_communication, 1, co::kPdoCobIdInvalid | (0x200 + n), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::rpdo_communication, 1, co::kPdoCobIdInvalid | (0x210 + n), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::rpdo_mapping, 0, 0, 1));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::rpdo_mapping, 1, co::map_entry(co::od::target_torque, 0, 16), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::rpdo_mapping, 2, co::map_entry(co::od::controlword, 0, 16), 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::rpdo_mapping, 0, 2, 1));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::rpdo_communication, 1, 0x210 + n, 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::modes_of_operation, 0, 10, 1));
  }
  r.nmt(co::NmtCommand::start);
  const co::PdoMapping rpdo{2, {co::map_entry(0x6071, 0, 16), co::map_entry(0x6040, 0, 16)}};
  auto cycle = [&](std::uint16_t cw, std::int16_t pm) {
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t v[2] = {static_cast<std::uint16_t>(pm), cw};
      r.client_of(j).send(co::pack_pdo(rpdo, 0x210u + r.node(j), v), 0);
    }
    return r.sync();
  };
  cycle(cia::cw::cmd_shutdown, 0);
  cycle(cia::cw::cmd_switch_on, 0);
  std::vector<CanFrame> f = cycle(cia::cw::cmd_enable_operation, 0);  // SYNC 3: odd, no TPDO1
  LONGS_EQUAL(0, r.count_id(f, 0x181));
  LONGS_EQUAL(1, r.count_id(f, 0x281));
  f = cycle(cia::cw::cmd_enable_operation, 7);
  LONGS_EQUAL(1, r.count_id(f, 0x181));
  for (int j = 0; j < 3; ++j) {
    CHECK(r.drive(j).state() == cia::State::operation_enabled);
    std::uint32_t torque = 0;
    CHECK(r.drive(j).read_object(co::od::target_torque, 0, torque));
    UNSIGNED_LONGS_EQUAL(7, torque);  // taken from the remapped position
    for (const CanFrame& x : f) {
      if (x.id == 0x180u + r.node(j)) {
        LONGS_EQUAL(7, x.dlc);
        CHECK(cia::decode_statusword(static_cast<std::uint16_t>(co::get_le(x, 0, 2))) == cia::State::operation_enabled);
        LONGS_EQUAL(10, x.data[2]);
        LONGS_EQUAL(co::position_counts(r.ch(j), r.plant.q()(j)), static_cast<std::int32_t>(co::get_le(x, 3, 4)));
      }
      if (x.id == 0x280u + r.node(j)) {
        LONGS_EQUAL(5, x.dlc);
        LONGS_EQUAL(0, x.data[0]);  // error register
        LONGS_EQUAL(co::velocity_counts(r.ch(j), r.plant.qd()(j)), static_cast<std::int32_t>(co::get_le(x, 1, 4)));
      }
    }
  }
  // The old COB-ID is no longer an RPDO of these drives.
  UNSIGNED_LONGS_EQUAL(0, r.emulator.counters().rx_unknown);
  r.rpdo(0, 0, 0);
  r.sync();
  UNSIGNED_LONGS_EQUAL(1, r.emulator.counters().rx_unknown);
  CHECK(r.drive(0).state() == cia::State::operation_enabled);
}

// ---- CiA 402 and the lock-step cycle ----------------------------------

TEST(EmulatedDrive, EnableSequenceThroughRpdosReachesOperationEnabledWithoutSteppingThePlant) {
  ArmRig r;
  r.drain();
  for (int j = 0; j < 3; ++j) UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::modes_of_operation, 0, 10, 1));
  // Pre-operational: SYNC runs the cycle, but no PDO goes out.
  std::vector<CanFrame> f = r.cycle(cia::cw::cmd_shutdown);
  CHECK_FALSE(r.sample(f, 0).have);
  r.nmt(co::NmtCommand::start);
  const cia::State expected[] = {cia::State::ready_to_switch_on, cia::State::switched_on, cia::State::operation_enabled};
  const std::uint16_t cws[] = {cia::cw::cmd_shutdown, cia::cw::cmd_switch_on, cia::cw::cmd_enable_operation};
  for (int k = 0; k < 3; ++k) {
    f = r.cycle(cws[k]);
    for (int j = 0; j < 3; ++j) {
      const Sample s = r.sample(f, j);
      CHECK(s.have && s.have_velocity);
      CHECK(s.state() == expected[k]);
      LONGS_EQUAL(co::position_counts(r.ch(j), sim::PaperScenarioOptions{}.initial_posture(j)), s.position);
      LONGS_EQUAL(0, s.velocity);
    }
  }
  const Sample s = r.sample(f, 0);
  CHECK((s.statusword & cia::sw::follows_command) != 0);
  UNSIGNED_LONGS_EQUAL(0, r.emulator.counters().plant_steps);  // enabled at this SYNC: not live before it
  DOUBLES_EQUAL(0.0, r.plant.time(), 0.0);
  UNSIGNED_LONGS_EQUAL(4, r.emulator.cycles());  // one in pre-operational, three enabling
  // Mode display mirrors 0x6060.
  UNSIGNED_LONGS_EQUAL(10, r.value_of(0, co::od::modes_of_operation_display, 0));
}

TEST(EmulatedDrive, LockStepMatchesThePlantSteppedDirectlyToTheLastCount) {
  ArmRig r;
  r.drain();
  std::vector<CanFrame> f = r.enable();
  ArmPlant ref(arm_config());
  ref.reset(sim::PaperScenarioOptions{}.initial_posture);
  for (int k = 0; k < 50; ++k) {
    // The firmware's cycle: gravity compensation at the measured posture and a wiggle.
    std::int16_t pm[3];
    r.hold(f, pm);
    for (int j = 0; j < 3; ++j) pm[j] = static_cast<std::int16_t>(pm[j] + std::lround(80.0 * std::sin(0.2 * k + j)));
    if (k == 20) pm[2] = 2500;  // beyond joint 3's 2000 per mille
    f = r.cycle(cia::cw::cmd_enable_operation, pm);
    Vec<double, 3> tau;
    std::int16_t applied[3];
    for (int j = 0; j < 3; ++j) {
      const int lim = r.ch(j).max_torque_per_mille;
      applied[j] = static_cast<std::int16_t>(std::clamp<int>(pm[j], -lim, lim));
      tau(j) = co::joint_torque(r.ch(j), applied[j]);
    }
    ref.step(tau);
    for (int j = 0; j < 3; ++j) {
      const Sample s = r.sample(f, j);
      CHECK(s.have && s.have_velocity);
      LONGS_EQUAL(co::position_counts(r.ch(j), ref.q()(j)), s.position);
      LONGS_EQUAL(co::velocity_counts(r.ch(j), ref.qd()(j)), s.velocity);
      LONGS_EQUAL(applied[j], s.torque);
      CHECK(s.state() == cia::State::operation_enabled);
      CHECK(((s.statusword & cia::sw::internal_limit) != 0) == (k == 20 && j == 2));
    }
    UNSIGNED_LONGS_EQUAL(k + 1, r.emulator.counters().plant_steps);
    DOUBLES_EQUAL(ref.time(), r.plant.time(), 0.0);
  }
  // The arm moved: the comparison is not between two resting plants.
  CHECK(std::abs(ref.q()(0) - sim::PaperScenarioOptions{}.initial_posture(0)) > 1e-5);
}

TEST(EmulatedDrive, QuickStopBrakesToStandstillThenSwitchOnDisabled) {
  ArmRig r;
  r.drain();
  std::vector<CanFrame> f = r.enable();
  std::int16_t pm[3];
  for (int k = 0; k < 100; ++k) {  // gravity compensation and a push on joint 1: the arm swings
    r.hold(f, pm, 3.0);
    f = r.cycle(cia::cw::cmd_enable_operation, pm);
  }
  const double v0 = rad_per_s(r.ch(0), r.sample(f, 0).velocity);
  CHECK(std::abs(v0) > 0.2);
  int reached[3] = {-1, -1, -1};
  bool braking_torque_seen = false;
  for (int k = 0; k < 400; ++k) {
    f = r.cycle(cia::cw::cmd_quick_stop);  // option 2 (the default): decelerate, then switch on disabled
    for (int j = 0; j < 3; ++j) {
      const Sample s = r.sample(f, j);
      if (s.state() == cia::State::quick_stop_active && s.torque != 0) braking_torque_seen = true;
      if (reached[j] < 0 && s.state() == cia::State::switch_on_disabled) {
        reached[j] = k;
        CHECK(std::abs(rad_per_s(r.ch(j), s.velocity)) < 0.01);  // standstill when the brake engages
      }
      if (reached[j] < 0) CHECK(s.state() == cia::State::quick_stop_active);
    }
  }
  CHECK(braking_torque_seen);
  // Along the 10 rad/s^2 ramp: |v0| / 10 s, to within the standstill band and a cycle.
  const int ramp = static_cast<int>(std::abs(v0) / r.drive(0).parameters().quick_stop_deceleration * 1000.0);
  CHECK(std::abs(reached[0] - ramp) <= 3);
  for (int j = 0; j < 3; ++j) {
    CHECK(reached[j] >= 0);
    CHECK(reached[j] < 300);  // within 0.3 s
    UNSIGNED_LONGS_EQUAL(1, r.drive(j).counters().quick_stops);
  }
  // Every brake holds: the plant no longer steps, no motor torque.
  const std::uint64_t steps = r.emulator.counters().plant_steps;
  const Sample before = r.sample(f, 0);
  for (int j = 0; j < 3; ++j) LONGS_EQUAL(0, r.sample(f, j).torque);
  for (int k = 0; k < 10; ++k) f = r.cycle(cia::cw::cmd_quick_stop);
  UNSIGNED_LONGS_EQUAL(steps, r.emulator.counters().plant_steps);
  LONGS_EQUAL(before.position, r.sample(f, 0).position);
}

TEST(EmulatedDrive, QuickStopOptionZeroDisablesAtOnce) {
  ArmRig r;
  r.drain();
  for (int j = 0; j < 3; ++j) UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::quick_stop_option, 0, 0, 2));
  std::vector<CanFrame> f = r.enable();
  std::int16_t pm[3];
  for (int k = 0; k < 50; ++k) {
    r.hold(f, pm, 1.5);
    f = r.cycle(cia::cw::cmd_enable_operation, pm);
  }
  CHECK(std::abs(rad_per_s(r.ch(0), r.sample(f, 0).velocity)) > 0.1);
  f = r.cycle(cia::cw::cmd_quick_stop);
  for (int j = 0; j < 3; ++j) CHECK(r.sample(f, j).state() == cia::State::switch_on_disabled);
}

TEST(EmulatedDrive, QuickStopOptionSixHoldsInQuickStopUntilANewEnableCommand) {
  ArmRig r;
  r.drain();
  for (int j = 0; j < 3; ++j) UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::quick_stop_option, 0, 6, 2));
  std::vector<CanFrame> f = r.enable();
  std::int16_t pm[3];
  for (int k = 0; k < 50; ++k) {
    r.hold(f, pm, 1.5);
    f = r.cycle(cia::cw::cmd_enable_operation, pm);
  }
  for (int k = 0; k < 300; ++k) f = r.cycle(cia::cw::cmd_quick_stop);
  std::int32_t stopped[3];
  for (int j = 0; j < 3; ++j) {
    const Sample s = r.sample(f, j);
    CHECK(s.state() == cia::State::quick_stop_active);  // stays (option 6), holding with the motor
    CHECK(std::abs(rad_per_s(r.ch(j), s.velocity)) < 1e-3);
    CHECK(s.torque != 0);  // the motor holds the arm against gravity, not the brake
    stopped[j] = s.position;
  }
  const std::uint64_t steps = r.emulator.counters().plant_steps;
  f = r.cycle(cia::cw::cmd_quick_stop);
  UNSIGNED_LONGS_EQUAL(steps + 1, r.emulator.counters().plant_steps);  // live: the plant steps
  for (int j = 0; j < 3; ++j) CHECK(std::abs(r.sample(f, j).position - stopped[j]) <= 2);
  // 16: enable operation leaves quick stop active for option codes 5..8.
  r.hold(f, pm);
  f = r.cycle(cia::cw::cmd_enable_operation, pm);
  for (int j = 0; j < 3; ++j) CHECK(r.sample(f, j).state() == cia::State::operation_enabled);
}

TEST(EmulatedDrive, AQuickStoppedJointIsHeldByItsBrakeWhileTheOthersMove) {
  ArmRig r;
  r.drain();
  std::vector<CanFrame> f = r.enable();
  std::int16_t pm[3];
  int sod_at = -1;
  std::int32_t held = 0, max_drift = 0;
  const std::uint64_t steps0 = r.emulator.counters().plant_steps;
  for (int k = 0; k < 500; ++k) {
    r.hold(f, pm, 0.8 * std::sin(0.02 * k));  // joint 1 swings the arm, and joint 3 with it
    for (int j = 0; j < 3; ++j) r.rpdo(j, j == 2 && k >= 50 ? cia::cw::cmd_quick_stop : cia::cw::cmd_enable_operation, pm[j]);
    f = r.sync();
    const Sample s = r.sample(f, 2);
    if (sod_at < 0 && s.state() == cia::State::switch_on_disabled) {
      sod_at = k;
      held = s.position;
    }
    if (sod_at >= 0) {
      CHECK(s.state() == cia::State::switch_on_disabled);
      max_drift = std::max(max_drift, std::abs(s.position - held));
    }
    CHECK(r.sample(f, 0).state() == cia::State::operation_enabled);
  }
  // Frozen: the joint coasts for half a period at up to the standstill
  // velocity after the brake engages (10.4 counts here), then the brake pulls
  // it back to within 2 counts (1e-6 rad).
  const double coast = r.drive(2).parameters().standstill_velocity * 0.5e-3 / r.ch(2).counts_to_rad();
  CHECK(max_drift <= coast + 2);
  CHECK(std::abs(r.sample(f, 2).position - held) <= 2);
  CHECK(sod_at > 50 && sod_at < 350);
  UNSIGNED_LONGS_EQUAL(steps0 + 500, r.emulator.counters().plant_steps);  // the others kept the plant going
  // ... and joint 1 did move while joint 3 was held.
  CHECK(std::abs(r.plant.q()(0) - sim::PaperScenarioOptions{}.initial_posture(0)) > 1e-3);
}

TEST(EmulatedDrive, TheFramePathAllocatesNothing) {
  ArmRig r;
  r.drain();
  for (int j = 0; j < 3; ++j) {
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::producer_heartbeat_time, 0, 5, 2));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::consumer_heartbeat_time, 1, std::uint32_t{kMasterNode} << 16 | 20, 4));
  }
  std::vector<CanFrame> f = r.enable();
  r.drive(0).set_tpdo_delay(2);
  r.drive(1).set_tpdo_drop(0.5, 3);
  std::size_t allocations = 0, frames = 0;
  CanFrame x;
  for (int k = 0; k < 300; ++k) {
    // RPDOs (joint 3 quick stops from cycle 100: velocity loop, then brake),
    // an SDO read, a heartbeat until cycle 200 (then its timeout), SYNC.
    for (int j = 0; j < 3; ++j) r.rpdo(j, j == 2 && k >= 100 ? cia::cw::cmd_quick_stop : cia::cw::cmd_enable_operation, 50);
    r.client[0]->send(co::encode_sdo({co::SdoKind::upload_request, co::od::statusword, 0, 0, 0}, r.node(k % 3)), 0);
    if (k < 200) r.client[0]->send(co::encode_heartbeat({kMasterNode, co::NmtState::operational}), 0);
    r.clock.advance(kNsPerMs);
    r.client[0]->send(co::encode_sync(), 0);
    {
      test::CountAllocations count;
      r.emulator.service(r.clock.now());
      allocations += count.count();
    }
    while (r.client[0]->pending() > 0 && r.client[0]->receive(x, 0) == CanResult::ok) ++frames;  // no hook: not empty
  }
  UNSIGNED_LONGS_EQUAL(0, allocations);
  CHECK(frames > 1000);
  UNSIGNED_LONGS_EQUAL(1, r.drive(2).counters().quick_stops);
  UNSIGNED_LONGS_EQUAL(1, r.drive(0).counters().heartbeat_timeouts);
  CHECK(r.drive(0).state() == cia::State::fault);  // 0x6007 = 1 (the default) on the timeout
  // Positive control: the counter sees an allocation.
  test::CountAllocations count;
  test::allocate_once();
  CHECK(count.count() > 0);
}

// ---- Deadlines ----------------------------------------------------------

TEST(EmulatedDrive, HeartbeatConsumerTimeoutRaisesEmcyAndQuickStop) {
  ArmRig r;
  r.drain();
  for (int j = 0; j < 3; ++j) {
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::consumer_heartbeat_time, 1, std::uint32_t{kMasterNode} << 16 | 50, 4));
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::abort_connection_option, 0, 3, 2));
  }
  const CanFrame master_heartbeat = co::encode_heartbeat({kMasterNode, co::NmtState::operational});
  std::vector<CanFrame> f = r.enable();
  std::int16_t pm[3];
  // Not armed yet: no heartbeat has come. 100 ms without one is fine.
  for (int k = 0; k < 100; ++k) {
    r.hold(f, pm, 1.0);
    f = r.cycle(cia::cw::cmd_enable_operation, pm);
    CHECK(r.emcys(f, 0).empty());
  }
  int last_heartbeat = 0, emcy_at = -1;
  for (int k = 0; k < 400; ++k) {
    if (k < 30) {
      r.send_all(master_heartbeat);
      last_heartbeat = k;
    }
    r.hold(f, pm, 1.0);
    f = r.cycle(cia::cw::cmd_enable_operation, pm);
    const std::vector<co::Emergency> e = r.emcys(f, 1);
    if (!e.empty()) {
      LONGS_EQUAL(-1, emcy_at);
      emcy_at = k;
      UNSIGNED_LONGS_EQUAL(co::emcy_code::heartbeat_error, e[0].error_code);
      UNSIGNED_LONGS_EQUAL(0x11, e[0].error_register);  // generic + communication
      for (int j = 0; j < 3; ++j) CHECK(r.drive(j).state() != cia::State::operation_enabled);
      CHECK(r.sample(f, 0).state() == cia::State::quick_stop_active);  // the arm was moving
    }
  }
  LONGS_EQUAL(last_heartbeat + 50, emcy_at);  // 50 ms after the last heartbeat
  for (int j = 0; j < 3; ++j) {
    UNSIGNED_LONGS_EQUAL(1, r.drive(j).counters().heartbeat_timeouts);
    UNSIGNED_LONGS_EQUAL(1, r.drive(j).counters().quick_stops);
    // Stopped, then braked; the master kept sending enable operation, but a
    // drive that stopped on its own stays stopped.
    CHECK(r.drive(j).state() == cia::State::switch_on_disabled);
  }
  CHECK((r.sample(f, 0).statusword & cia::sw::warning) != 0);  // the error register keeps the heartbeat error
}

TEST(EmulatedDrive, RpdoTimeoutRaisesEmcyAndTheAbortConnectionReaction) {
  const struct {
    int option;
    cia::State after;
  } cases[] = {{3, cia::State::quick_stop_active}, {2, cia::State::switch_on_disabled}, {1, cia::State::fault}};
  for (const auto& c : cases) {
    ArmRig r;
    r.drain();
    for (int j = 0; j < 3; ++j) {
      UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::rpdo_communication, 5, 20, 2));
      UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::abort_connection_option, 0, static_cast<std::uint32_t>(c.option), 2));
    }
    std::vector<CanFrame> f = r.enable();
    std::int16_t pm[3];
    for (int k = 0; k < 50; ++k) {
      r.hold(f, pm, 1.0);
      f = r.cycle(cia::cw::cmd_enable_operation, pm);
    }
    int emcy_at = -1;
    for (int k = 0; k < 40 && emcy_at < 0; ++k) {
      f = r.sync();  // the firmware stopped sending RPDOs
      const std::vector<co::Emergency> e = r.emcys(f, 0);
      if (!e.empty()) {
        emcy_at = k;
        UNSIGNED_LONGS_EQUAL(co::emcy_code::rpdo_timeout, e[0].error_code);
        CHECK(r.sample(f, 0).state() == c.after);  // joint 1 was moving: still braking in quick stop
        if (c.option != 3) CHECK(r.sample(f, 2).state() == c.after);
      }
    }
    LONGS_EQUAL(19, emcy_at);  // the last RPDO came with SYNC -1: 20 ms later
    UNSIGNED_LONGS_EQUAL(1, r.drive(0).counters().rpdo_timeouts);
    UNSIGNED_LONGS_EQUAL(c.option == 3 ? 1 : 0, r.drive(0).counters().quick_stops);
    UNSIGNED_LONGS_EQUAL(c.option == 1 ? 1 : 0, r.drive(0).counters().faults);
  }
}

// ---- Fault injection ----------------------------------------------------

TEST(EmulatedDrive, InjectedFaultRaisesEmcyAndFaultUntilAFaultReset) {
  ArmRig r;
  r.drain();
  std::vector<CanFrame> f = r.enable();
  std::int16_t pm[3];
  for (int k = 0; k < 10; ++k) {
    r.hold(f, pm);
    f = r.cycle(cia::cw::cmd_enable_operation, pm);
  }
  r.drive(1).inject_fault(co::emcy_code::overcurrent, r.clock.now());
  f = r.drain();
  std::vector<co::Emergency> e = r.emcys(f, 1);
  LONGS_EQUAL(1, static_cast<long>(e.size()));
  UNSIGNED_LONGS_EQUAL(co::emcy_code::overcurrent, e[0].error_code);
  UNSIGNED_LONGS_EQUAL(0x03, e[0].error_register);  // generic + current
  CHECK(r.drive(1).state() == cia::State::fault_reaction_active);
  const std::uint64_t steps = r.emulator.counters().plant_steps;
  r.hold(f, pm);
  f = r.cycle(cia::cw::cmd_enable_operation, pm);
  CHECK(r.sample(f, 1).state() == cia::State::fault);
  CHECK((r.sample(f, 1).statusword & cia::sw::fault) != 0);
  CHECK(r.sample(f, 0).state() == cia::State::operation_enabled);  // the others go on
  UNSIGNED_LONGS_EQUAL(steps + 1, r.emulator.counters().plant_steps);
  // Enable operation does nothing in fault; the rising edge of bit 7 resets it (15).
  for (int k = 0; k < 3; ++k) f = r.cycle(cia::cw::cmd_enable_operation, pm);
  CHECK(r.sample(f, 1).state() == cia::State::fault);
  for (int j = 0; j < 3; ++j) r.rpdo(j, j == 1 ? cia::cw::cmd_fault_reset : cia::cw::cmd_enable_operation, pm[j]);
  f = r.sync();
  CHECK(r.sample(f, 1).state() == cia::State::switch_on_disabled);
  e = r.emcys(f, 1);
  LONGS_EQUAL(1, static_cast<long>(e.size()));
  UNSIGNED_LONGS_EQUAL(co::emcy_code::no_error, e[0].error_code);
  UNSIGNED_LONGS_EQUAL(0, e[0].error_register);
  UNSIGNED_LONGS_EQUAL(0, r.value_of(1, co::od::error_register, 0));
  // Over SDO (0x2000), as a HIL test would: EMCY with the code written.
  UNSIGNED_LONGS_EQUAL(0, r.write(0, sim::kFaultInjectionObject, 0, co::emcy_code::motor_overtemperature, 2));
  e = r.emcys(r.log, 0);
  CHECK(!e.empty());
  UNSIGNED_LONGS_EQUAL(co::emcy_code::motor_overtemperature, e.back().error_code);
  UNSIGNED_LONGS_EQUAL(0x09, e.back().error_register);  // generic + temperature
  UNSIGNED_LONGS_EQUAL(2, r.emulator.counters().faults_injected);
}

TEST(EmulatedDrive, WrongDlcRpdoRaisesEmcy8210AndIsNotProcessed) {
  ArmRig r;
  r.drain();
  std::vector<CanFrame> f = r.enable();
  const std::int16_t pm[3] = {100, 10, 10};
  r.cycle(cia::cw::cmd_enable_operation, pm);
  const std::uint8_t dlcs[] = {3, 8, 0};
  for (std::uint8_t dlc : dlcs) {
    CanFrame bad;
    bad.id = co::cob_id(co::Function::rpdo1, r.node(0));
    bad.dlc = dlc;
    co::put_le(bad, 0, 2, 0x0000);  // would be disable voltage
    co::put_le(bad, 2, 2, 500);
    r.client_of(0).send(bad, 0);
    for (int j = 1; j < 3; ++j) r.rpdo(j, cia::cw::cmd_enable_operation, pm[j]);
    f = r.sync();
    const std::vector<co::Emergency> e = r.emcys(f, 0);
    LONGS_EQUAL(1, static_cast<long>(e.size()));
    UNSIGNED_LONGS_EQUAL(co::emcy_code::pdo_length, e[0].error_code);
    std::uint32_t torque = 0;
    CHECK(r.drive(0).read_object(co::od::target_torque, 0, torque));
    UNSIGNED_LONGS_EQUAL(100, torque);  // the last good RPDO's
    CHECK(r.sample(f, 0).state() == cia::State::operation_enabled);
  }
  UNSIGNED_LONGS_EQUAL(3, r.drive(0).counters().rpdo_length_errors);
}

TEST(EmulatedDrive, ASilentDriveSendsNothingButStillActs) {
  ArmRig r;
  r.drain();
  for (int j = 0; j < 3; ++j) UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::producer_heartbeat_time, 0, 10, 2));
  r.nmt(co::NmtCommand::start);
  r.drive(1).set_silent(true);
  co::SdoMessage req{co::SdoKind::upload_request, co::od::device_type, 0, 0, 0}, reply;
  CHECK_FALSE(r.sdo(1, req, reply));
  std::vector<CanFrame> all;
  for (int k = 0; k < 30; ++k)
    for (const CanFrame& x : r.cycle(cia::cw::cmd_shutdown)) all.push_back(x);
  for (const CanFrame& x : all) CHECK(co::node_of(co::Function::heartbeat, x.id) != 2 && x.id != 0x182 && x.id != 0x282);
  CHECK(r.count_id(all, 0x181) == 30);
  CHECK(r.count_id(all, 0x701) >= 2);
  CHECK(r.drive(1).state() == cia::State::ready_to_switch_on);  // it acted on its RPDOs
  CHECK(r.drive(1).counters().tx_suppressed > 0);
  r.drive(1).set_silent(false);
  CHECK(r.sdo(1, req, reply));
}

TEST(EmulatedDrive, ABusOffDriveNeitherSendsNorReceivesAndRecoversWithEmcy8140) {
  ArmRig r;
  r.drain();
  r.nmt(co::NmtCommand::start);
  r.drive(1).set_bus_off(true, r.clock.now());
  std::vector<CanFrame> f = r.cycle(cia::cw::cmd_shutdown);
  CHECK(r.sample(f, 0).state() == cia::State::ready_to_switch_on);
  CHECK_FALSE(r.sample(f, 1).have);
  CHECK(r.drive(1).state() == cia::State::switch_on_disabled);  // its RPDO never arrived
  co::SdoMessage req{co::SdoKind::upload_request, co::od::device_type, 0, 0, 0}, reply;
  CHECK_FALSE(r.sdo(1, req, reply));
  r.drive(1).set_bus_off(false, r.clock.now());
  const std::vector<co::Emergency> e = r.emcys(r.drain(), 1);
  LONGS_EQUAL(1, static_cast<long>(e.size()));
  UNSIGNED_LONGS_EQUAL(sim::kEmcyRecoveredFromBusOff, e[0].error_code);
  f = r.cycle(cia::cw::cmd_shutdown);
  CHECK(r.sample(f, 1).state() == cia::State::ready_to_switch_on);
}

TEST(EmulatedDrive, TpdoDropsAreDeterministicPerSeed) {
  auto pattern = [](std::uint32_t seed) {
    ArmRig r;
    r.drain();
    r.nmt(co::NmtCommand::start);
    r.drive(0).set_tpdo_drop(0.3, seed);
    std::vector<bool> got;
    long velocity_frames = 0;
    for (int k = 0; k < 200; ++k) {
      const Sample s = r.sample(r.sync(), 0);
      got.push_back(s.have);
      velocity_frames += s.have_velocity ? 1 : 0;
    }
    const long sent = std::count(got.begin(), got.end(), true);
    UNSIGNED_LONGS_EQUAL((200 - sent) + (200 - velocity_frames), r.drive(0).counters().tx_dropped);  // TPDO1 and TPDO2
    return got;
  };
  const std::vector<bool> a = pattern(7), b = pattern(7), c = pattern(8);
  CHECK(a == b);
  CHECK(a != c);
  const long sent = std::count(a.begin(), a.end(), true);
  CHECK(sent > 110 && sent < 170);  // about 70 % of 200 TPDO1s
}

TEST(EmulatedDrive, TpdoDelayShiftsTheSamplesByKCycles) {
  ArmRig r;
  r.drain();
  std::vector<CanFrame> f = r.enable();
  r.drive(0).set_tpdo_delay(3);
  std::vector<std::int32_t> sent, actual;
  std::int16_t pm[3];
  for (int k = 0; k < 40; ++k) {
    r.hold(f, pm, 1.0);
    f = r.cycle(cia::cw::cmd_enable_operation, pm);
    const Sample s = r.sample(f, 0);
    if (k < 3) CHECK_FALSE(s.have);
    if (s.have) sent.push_back(s.position);
    std::uint32_t v = 0;
    r.drive(0).read_object(co::od::position_actual, 0, v);
    actual.push_back(static_cast<std::int32_t>(v));
  }
  LONGS_EQUAL(37, static_cast<long>(sent.size()));
  for (std::size_t i = 0; i < sent.size(); ++i) LONGS_EQUAL(actual[i], sent[i]);
  CHECK(actual.back() != actual[actual.size() - 4]);  // the arm moved, so the shift shows
}

TEST(EmulatedDrive, MalformedFramesWrongDlcTpdoAndAnUnknownCobId) {
  ArmRig r;
  r.drain();
  r.nmt(co::NmtCommand::start);
  r.drive(0).set_tpdo_wrong_dlc(true);
  r.drive(2).set_unknown_cob_id(true);
  const std::vector<CanFrame> f = r.sync();
  for (const CanFrame& x : f) {
    if (x.id == 0x181) LONGS_EQUAL(7, x.dlc);
    if (x.id == 0x281) LONGS_EQUAL(3, x.dlc);
  }
  LONGS_EQUAL(1, r.count_id(f, 0x383));
  CHECK(r.sample(f, 2).have);  // its own TPDOs are fine
  UNSIGNED_LONGS_EQUAL(3, r.emulator.counters().tx_malformed);
}

TEST(EmulatedDrive, NmtStopPreOperationalResetCommunicationAndResetNode) {
  ArmRig r;
  r.drain();
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::producer_heartbeat_time, 0, 5, 2));
  UNSIGNED_LONGS_EQUAL(0, r.write(0, co::od::abort_connection_option, 0, 3, 2));
  std::vector<CanFrame> f = r.enable();
  CHECK(r.sample(f, 0).have);
  // Stopped: no PDO, no SDO answer, only the heartbeat (state 0x04); leaving
  // operational while enabled is a lost connection (0x6007 = 3: quick stop).
  r.nmt(co::NmtCommand::stop, r.node(0));
  UNSIGNED_LONGS_EQUAL(1, r.drive(0).counters().quick_stops);
  std::vector<CanFrame> all;
  for (int k = 0; k < 10; ++k)
    for (const CanFrame& x : r.cycle(cia::cw::cmd_enable_operation)) all.push_back(x);
  LONGS_EQUAL(0, r.count_id(all, 0x181));
  LONGS_EQUAL(10, r.count_id(all, 0x182));
  CHECK(r.count_id(all, 0x701) >= 1);
  for (const CanFrame& x : all)
    if (x.id == 0x701) LONGS_EQUAL(0x04, x.data[0]);
  co::SdoMessage req{co::SdoKind::upload_request, co::od::device_type, 0, 0, 0}, reply;
  CHECK_FALSE(r.sdo(0, req, reply));
  // Pre-operational: SDO again, still no PDO.
  r.nmt(co::NmtCommand::enter_pre_operational, r.node(0));
  CHECK(r.sdo(0, req, reply));
  LONGS_EQUAL(0, r.count_id(r.sync(), 0x181));
  // Reset communication: 0x1000-0x1FFF to defaults, a boot-up message; 0x6060 stays.
  f = r.nmt(co::NmtCommand::reset_communication, r.node(0));
  LONGS_EQUAL(1, r.count_id(f, 0x701));
  UNSIGNED_LONGS_EQUAL(0, f[0].data[0]);
  CHECK(r.drive(0).nmt_state() == co::NmtState::pre_operational);
  UNSIGNED_LONGS_EQUAL(0, r.value_of(0, co::od::producer_heartbeat_time, 0));
  UNSIGNED_LONGS_EQUAL(10, r.value_of(0, co::od::modes_of_operation, 0));
  // Reset node: everything to defaults.
  f = r.nmt(co::NmtCommand::reset_node, r.node(0));
  LONGS_EQUAL(1, r.count_id(f, 0x701));
  UNSIGNED_LONGS_EQUAL(0, r.value_of(0, co::od::modes_of_operation, 0));
  UNSIGNED_LONGS_EQUAL(1, r.value_of(0, co::od::abort_connection_option, 0));
  CHECK(r.drive(0).state() == cia::State::switch_on_disabled);
  // The others never left operational.
  CHECK(r.drive(1).nmt_state() == co::NmtState::operational);
}

// ---- The EDS ------------------------------------------------------------

namespace {
// A small CiA 306 reader: sections of key=value, ';' comments, keys case-insensitive.
using Eds = std::map<std::string, std::map<std::string, std::string>>;
std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
std::string trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}
Eds read_eds(const char* path) {
  Eds eds;
  std::ifstream in(path);
  std::string line, section;
  while (std::getline(in, line)) {
    line = trim(line);
    if (line.empty() || line[0] == ';') continue;
    if (line.front() == '[' && line.back() == ']') {
      section = lower(line.substr(1, line.size() - 2));
      eds[section];
      continue;
    }
    const std::size_t eq = line.find('=');
    if (eq != std::string::npos) eds[section][lower(trim(line.substr(0, eq)))] = trim(line.substr(eq + 1));
  }
  return eds;
}
long number(const std::string& s) { return std::strtol(s.c_str(), nullptr, 0); }
}  // namespace

TEST_GROUP(EmulatedDriveEds){};

TEST(EmulatedDriveEds, EveryObjectMatchesTheEdsBothWays) {
  const Eds eds = read_eds(OSFTDE_DRIVE_EDS);
  CHECK(eds.count("fileinfo") == 1 && eds.count("deviceinfo") == 1);
  std::size_t n = 0;
  const sim::ObjectEntry* t = sim::EmulatedDrive::object_table(n);
  std::map<int, int> subs;  // index -> entries
  for (std::size_t i = 0; i < n; ++i) ++subs[t[i].index];
  std::set<std::string> expected_sections;
  for (std::size_t i = 0; i < n; ++i) {
    const sim::ObjectEntry& e = t[i];
    char name[16];
    const bool var = subs[e.index] == 1 && e.subindex == 0;
    std::snprintf(name, sizeof name, var ? "%04x" : "%04xsub%x", e.index, e.subindex);
    expected_sections.insert(name);
    const auto s = eds.find(name);
    if (s == eds.end()) FAIL(("object missing from the EDS: " + std::string(name)).c_str());
    const auto& k = s->second;
    const std::string where = std::string(name) + " " + e.name;
    LONGS_EQUAL_TEXT(static_cast<long>(e.type), number(k.at("datatype")), where.c_str());
    STRCMP_EQUAL_TEXT(sim::to_string(e.access), lower(k.at("accesstype")).c_str(), where.c_str());
    LONGS_EQUAL_TEXT(e.pdo_mappable ? 1 : 0, number(k.at("pdomapping")), where.c_str());
    LONGS_EQUAL_TEXT(7, number(k.at("objecttype")), where.c_str());
    const std::string d = k.at("defaultvalue");
    if (e.type == co::DataType::visible_string) {  // CiA 306: a string's DefaultValue is its characters
      CHECK_TEXT(e.text != nullptr, where.c_str());
      STRCMP_EQUAL_TEXT(e.text, d.c_str(), where.c_str());
      LONGS_EQUAL_TEXT(std::strlen(e.text), e.default_value, where.c_str());
      CHECK_TEXT(var, where.c_str());  // a plain variable: no parent section to check
      continue;
    }
    const int bits = 8 * co::size_of(e.type);
    const bool is_signed = e.type == co::DataType::integer8 || e.type == co::DataType::integer16 || e.type == co::DataType::integer32;
    const long def = is_signed ? co::as_signed(e.default_value, bits) : static_cast<long>(e.default_value);
    if (e.default_from == sim::DefaultFrom::node_id) {
      STRCMP_EQUAL_TEXT("$nodeid+", lower(d.substr(0, 8)).c_str(), where.c_str());
      LONGS_EQUAL_TEXT(def, number(d.substr(8)), where.c_str());
    } else {
      LONGS_EQUAL_TEXT(def, number(d), where.c_str());
    }
    if (!var) {  // the parent section of a record or array
      char parent[8];
      std::snprintf(parent, sizeof parent, "%04x", e.index);
      expected_sections.insert(parent);
      CHECK_TEXT(eds.count(parent) == 1, parent);
      LONGS_EQUAL_TEXT(subs[e.index], number(eds.at(parent).at("subnumber")), parent);
    }
  }
  // The other way: every object section of the EDS is in the dictionary, and
  // the object lists name exactly the dictionary's indices.
  std::set<int> listed;
  for (const char* list : {"mandatoryobjects", "optionalobjects", "manufacturerobjects"}) {
    const auto& l = eds.at(list);
    const long count = number(l.at("supportedobjects"));
    for (long i = 1; i <= count; ++i) listed.insert(static_cast<int>(number(l.at(std::to_string(i)))));
    LONGS_EQUAL(count + 1, static_cast<long>(l.size()));
  }
  std::set<int> indices;
  for (const auto& s : subs) indices.insert(s.first);
  CHECK(listed == indices);
  for (const auto& s : eds) {
    const bool object = s.first.size() >= 4 && std::isxdigit(static_cast<unsigned char>(s.first[0])) &&
                        s.first.find_first_not_of("0123456789abcdefsub") == std::string::npos;
    if (object) CHECK_TEXT(expected_sections.count(s.first) == 1, ("EDS section not in the dictionary: " + s.first).c_str());
  }
  // The sections are [1000], not [1000sub0], for plain variables; 0x1018 is a record.
  CHECK(eds.count("1000") == 1 && eds.count("1018sub1") == 1 && eds.count("1018") == 1);
}

// ---- The emulator: bus groups, setup, fault specs ----------------------

TEST_GROUP(DriveEmulator){};

TEST(DriveEmulator, PandaOnTwoBusesStepsOnlyOnceEveryBusHasItsSync) {
  Rig<PandaPlant> r(panda_config(), sim::GaussScenarioOptions{}.rest_posture, sim::Robot::panda, 4);
  CHECK(r.ok);
  r.drain();
  for (int j = 0; j < 7; ++j) {
    LONGS_EQUAL(j < 4 ? 0 : 1, r.ch(j).bus);
    UNSIGNED_LONGS_EQUAL(0, r.write(j, co::od::modes_of_operation, 0, 10, 1));
  }
  r.nmt(co::NmtCommand::start);
  r.cycle(cia::cw::cmd_shutdown);
  r.cycle(cia::cw::cmd_switch_on);
  std::vector<CanFrame> f = r.cycle(cia::cw::cmd_enable_operation);
  for (int j = 0; j < 7; ++j) CHECK(r.sample(f, j).state() == cia::State::operation_enabled);
  PandaPlant ref(panda_config());
  ref.reset(sim::GaussScenarioOptions{}.rest_posture);
  for (int k = 0; k < 20; ++k) {
    std::int16_t pm[7];
    Vec<double, 7> tau;
    SpatialKinematics<double, 7> kin;
    Vec<double, 7> q;
    for (int j = 0; j < 7; ++j) q(j) = co::joint_position(r.ch(j), r.sample(f, j).position);
    forward_kinematics(ref.config().model, q, kin);
    const Vec<double, 7> g = gravity_torque(ref.config().model, kin);
    for (int j = 0; j < 7; ++j) {
      pm[j] = co::torque_per_mille(r.ch(j), g(j) + 0.5 * std::sin(0.3 * k + j));
      tau(j) = co::joint_torque(r.ch(j), pm[j]);
      r.rpdo(j, cia::cw::cmd_enable_operation, pm[j]);
    }
    // SYNC on the first bus only: the cycle waits for the second.
    r.clock.advance(kNsPerMs);
    r.client[0]->send(co::encode_sync(), 0);
    f = r.drain();
    CHECK(f.empty());
    UNSIGNED_LONGS_EQUAL(k, r.emulator.counters().plant_steps);
    r.client[1]->send(co::encode_sync(), 0);
    f = r.drain();
    ref.step(tau);
    for (int j = 0; j < 7; ++j) {
      const Sample s = r.sample(f, j);
      CHECK(s.have);
      LONGS_EQUAL(co::position_counts(r.ch(j), ref.q()(j)), s.position);
      LONGS_EQUAL(co::velocity_counts(r.ch(j), ref.qd()(j)), s.velocity);
    }
  }
  UNSIGNED_LONGS_EQUAL(0, r.emulator.counters().incomplete_cycles);
  // A bus whose SYNC stops: the other bus's second SYNC runs the cycle anyway.
  r.client[0]->send(co::encode_sync(), 0);
  r.client[0]->send(co::encode_sync(), 0);
  r.drain();
  UNSIGNED_LONGS_EQUAL(1, r.emulator.counters().incomplete_cycles);
}

TEST(DriveEmulator, SetupRejectsABadGroup) {
  ArmPlant plant(arm_config());
  plant.reset(sim::PaperScenarioOptions{}.initial_posture);
  sim::PlantAdapter<ArmPlant> adapter(plant);
  sim::VirtualCanBus bus0, bus1;
  hal::CanIface* b[2] = {bus0.open(), bus1.open()};
  sim::RobotJointMap m = sim::robot_joint_map(sim::Robot::paper_3dof);
  sim::DriveEmulator e;
  CHECK_FALSE(e.setup(adapter, m.channel.data(), 2, b, 1));  // the plant has 3 joints
  m.channel[2].node = m.channel[0].node;
  CHECK_FALSE(e.setup(adapter, m.channel.data(), 3, b, 1));
  STRCMP_EQUAL(co::to_string(co::JointMapError::duplicate_node), e.error());
  m = sim::robot_joint_map(sim::Robot::paper_3dof);
  CHECK_FALSE(e.setup(adapter, m.channel.data(), 3, b, 2));  // bus 1 carries no drive
  m = sim::robot_joint_map(sim::Robot::paper_3dof, 1, 2);
  CHECK(e.setup(adapter, m.channel.data(), 3, b, 2));
  m.channel[1].node = 0;
  CHECK_FALSE(e.setup(adapter, m.channel.data(), 3, b, 2));
}

TEST(DriveEmulator, FaultSpecsParseAndScheduleAtTheirCycle) {
  sim::FaultSpec f;
  CHECK(sim::parse_fault_spec("2:fault=0x4310@500", f));
  LONGS_EQUAL(1, f.joint);
  CHECK(f.kind == sim::FaultSpec::Kind::fault);
  DOUBLES_EQUAL(0x4310, f.value, 0.0);
  UNSIGNED_LONGS_EQUAL(500, f.start_cycle);
  CHECK(sim::parse_fault_spec("1:fault", f));
  DOUBLES_EQUAL(co::emcy_code::overcurrent, f.value, 0.0);
  CHECK(sim::parse_fault_spec("3:drop=0.25,42@10-20", f));
  CHECK(f.kind == sim::FaultSpec::Kind::drop);
  DOUBLES_EQUAL(0.25, f.value, 0.0);
  UNSIGNED_LONGS_EQUAL(42, f.seed);
  UNSIGNED_LONGS_EQUAL(10, f.start_cycle);
  UNSIGNED_LONGS_EQUAL(20, f.end_cycle);
  CHECK(sim::parse_fault_spec("1:delay=3", f));
  CHECK(sim::parse_fault_spec("1:bus-off@5-9", f));
  CHECK(sim::parse_fault_spec("1:silence", f));
  CHECK(sim::parse_fault_spec("1:bad-dlc", f));
  CHECK(sim::parse_fault_spec("1:unknown-cob", f));
  // Joints are 1..DriveEmulator::kMaxJoints (12).
  const char* bad[] = {"", "1", "0:fault", "13:fault", "1:explode", "1:drop", "1:drop=1.5", "1:delay=0",
                       "1:delay=17", "1:silence=1", "1:fault@x", "1:fault@5-5", "1:fault=0"};
  for (const char* s : bad) CHECK_FALSE_TEXT(sim::parse_fault_spec(s, f), s);

  ArmRig r;
  r.drain();
  r.nmt(co::NmtCommand::start);
  sim::FaultSpec silence;
  CHECK(sim::parse_fault_spec("2:silence@3-5", silence));
  CHECK(r.emulator.schedule_fault(silence));
  sim::FaultSpec fault;
  CHECK(sim::parse_fault_spec("3:fault=0x3210@4", fault));
  CHECK(r.emulator.schedule_fault(fault));
  bool have[8] = {};
  for (int k = 0; k < 8; ++k) {
    const std::vector<CanFrame> x = r.sync();
    have[k] = r.sample(x, 1).have;
    if (k == 4) {
      const std::vector<co::Emergency> e = r.emcys(x, 2);
      LONGS_EQUAL(1, static_cast<long>(e.size()));
      UNSIGNED_LONGS_EQUAL(0x3210, e[0].error_code);
      CHECK(r.sample(x, 2).state() == cia::State::fault);
    }
  }
  // Silent for the cycles that start with 3 and 4 completed.
  CHECK(have[0] && have[1] && have[2] && !have[3] && !have[4] && have[5] && have[6]);
}

TEST(DriveEmulator, RotorPlantIsTheClosedFormOfAConstantTorque) {
  // J q'' = tau with tau held: q(t) = q0 + v0 t + tau t^2 / (2 J), exact per period.
  constexpr int n = 12;
  const double period = 4e-3, inertia = 0.01;
  sim::RotorPlant p(n, period, inertia);
  CHECK_EQUAL(n, p.dof());
  CHECK_EQUAL(sim::RotorPlant::kMax, sim::RotorPlant(99, period).dof());  // clamped to the emulator's maximum
  double tau[n], q[n], qd[n], m[n * n], h[n];
  for (int i = 0; i < n; ++i) tau[i] = 0.1 * (i + 1) * (i % 2 ? -1 : 1);
  for (int k = 0; k < 250; ++k) p.step(tau);
  p.state(q, qd);
  const double t = 250 * period;
  DOUBLES_EQUAL(1.0, p.time(), 1e-12);
  for (int i = 0; i < n; ++i) {
    DOUBLES_EQUAL(tau[i] / inertia * t * t / 2, q[i], 1e-9);
    DOUBLES_EQUAL(tau[i] / inertia * t, qd[i], 1e-9);
  }
  p.dynamics(m, h);
  for (int i = 0; i < n; ++i) {
    DOUBLES_EQUAL(0.0, h[i], 0.0);
    for (int j = 0; j < n; ++j) DOUBLES_EQUAL(i == j ? inertia : 0.0, m[i * n + j], 0.0);
  }
  // Its joint map: nodes 1..n, half on each of two buses, the drive units of the header.
  const sim::RobotJointMap map = sim::robot_joint_map(sim::Robot::rotors, 1, 6, n);
  CHECK_EQUAL(n, map.joints);
  CHECK_EQUAL(2, sim::robot_bus_count(map));
  CHECK_EQUAL(0, sim::robot_dof(sim::Robot::rotors, 13));
  for (int i = 0; i < n; ++i) {
    CHECK_EQUAL(i + 1, map.channel[static_cast<std::size_t>(i)].node);
    CHECK_EQUAL(i < 6 ? 0 : 1, map.channel[static_cast<std::size_t>(i)].bus);
    DOUBLES_EQUAL(30.0, map.channel[static_cast<std::size_t>(i)].torque_limit(), 1e-12);  // 0.1 N m x 100 x 3
  }
}
