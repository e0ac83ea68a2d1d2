// The CANopen codecs, the CiA 402 state machine, the PDO packing, the joint
// map and the bus load, each against an independent source: byte patterns
// written out by hand from CiA 301/402 (not produced by our encoders), the
// statusword table of CiA 402-2 table 30, and the frame-length formula of
// Davis et al. counted bit by bit.
#include <cmath>
#include <cstring>

#include "osftde/hal/canopen/bus_load.hpp"
#include "osftde/hal/canopen/cia402.hpp"
#include "osftde/hal/canopen/joint_map.hpp"
#include "osftde/hal/canopen/master.hpp"
#include "osftde/hal/canopen/pdo.hpp"
#include "osftde/hal/canopen/protocol.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde::hal;
using namespace osftde::hal::canopen;

namespace {
CanFrame frame(std::uint32_t id, std::initializer_list<int> bytes) {
  CanFrame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (int b : bytes) f.data[i++] = static_cast<std::uint8_t>(b);
  return f;
}
void check_bytes(const CanFrame& f, std::uint32_t id, std::initializer_list<int> bytes) {
  CHECK_EQUAL(id, f.id);
  CHECK_EQUAL(bytes.size(), f.dlc);
  std::size_t i = 0;
  for (int b : bytes) {
    CHECK_EQUAL(b, f.data[i]);
    ++i;
  }
}
}  // namespace

TEST_GROUP(CanOpenCodec){};

TEST(CanOpenCodec, NmtStartNodeIsTwoBytesOnCobIdZero) {
  check_bytes(encode_nmt({NmtCommand::start, 5}), 0x000, {0x01, 0x05});
  NmtFrame m;
  CHECK(decode_nmt(frame(0x000, {0x82, 0x00}), m));
  CHECK(m.command == NmtCommand::reset_communication);
  CHECK_EQUAL(0, m.node);
  CHECK_FALSE(decode_nmt(frame(0x000, {0x03, 0x05}), m));        // no such command
  CHECK_FALSE(decode_nmt(frame(0x000, {0x01}), m));              // DLC 1
  CHECK_FALSE(decode_nmt(frame(0x000, {0x01, 0x80}), m));        // node 128
}

TEST(CanOpenCodec, RestrictedCobIdsAreThoseOfCia301Table) {
  // The table's bounds, written out: restricted, and the identifier either side not.
  const std::uint32_t ranges[][2] = {{0x000, 0x07F}, {0x101, 0x180}, {0x581, 0x5FF},
                                     {0x601, 0x67F}, {0x6E0, 0x6FF}, {0x701, 0x7FF}};
  int restricted = 0;
  for (std::uint32_t id = 0; id <= 0x7FF; ++id) restricted += restricted_cob_id(id);
  int in_table = 0;
  for (const auto& r : ranges) {
    CHECK(restricted_cob_id(r[0]));
    CHECK(restricted_cob_id(r[1]));
    in_table += static_cast<int>(r[1] - r[0] + 1);
  }
  CHECK_EQUAL(in_table, restricted);
  CHECK_FALSE(restricted_cob_id(0x080));  // SYNC (configurable, 0x1005)
  CHECK_FALSE(restricted_cob_id(0x100));  // TIME
  CHECK_FALSE(restricted_cob_id(0x6DF));
  // Every node's default PDO and EMCY identifiers are allowed; its SDO and heartbeat ones are not.
  for (int n = 1; n <= kMaxNodeId; ++n) {
    const auto node = static_cast<std::uint8_t>(n);
    for (Function f : {Function::emcy, Function::tpdo1, Function::rpdo1, Function::tpdo2, Function::rpdo2,
                       Function::tpdo3, Function::rpdo3, Function::tpdo4, Function::rpdo4})
      CHECK_FALSE(restricted_cob_id(cob_id(f, node)));
    for (Function f : {Function::sdo_tx, Function::sdo_rx, Function::heartbeat}) CHECK(restricted_cob_id(cob_id(f, node)));
  }
}

TEST(CanOpenCodec, HeartbeatAndSync) {
  check_bytes(encode_heartbeat({3, NmtState::operational}), 0x703, {0x05});
  Heartbeat h;
  CHECK(decode_heartbeat(frame(0x77F, {0x7F}), h));
  CHECK_EQUAL(127, h.node);
  CHECK(h.state == NmtState::pre_operational);
  CHECK_FALSE(decode_heartbeat(frame(0x703, {0x06}), h));  // not a state
  CHECK_FALSE(decode_heartbeat(frame(0x700, {0x05}), h));  // node 0
  CHECK_FALSE(decode_heartbeat(frame(0x703, {0x05, 0}), h));
  check_bytes(encode_sync(), 0x080, {});
  std::uint8_t counter = 9;
  CHECK(decode_sync(frame(0x080, {}), counter));
  CHECK_EQUAL(0, counter);
  CHECK(decode_sync(frame(0x080, {240}), counter));
  CHECK_EQUAL(240, counter);
  CHECK_FALSE(decode_sync(frame(0x080, {241}), counter));
}

TEST(CanOpenCodec, EmergencyFields) {
  // EMCY of node 2: 0x2310 over-current, error register 0x03 (generic + current).
  Emergency e;
  CHECK(decode_emcy(frame(0x082, {0x10, 0x23, 0x03, 1, 2, 3, 4, 5}), e));
  CHECK_EQUAL(2, e.node);
  CHECK_EQUAL(0x2310, e.error_code);
  CHECK_EQUAL(0x03, e.error_register);
  CHECK_EQUAL(5, e.manufacturer[4]);
  STRCMP_EQUAL("continuous over-current", emcy_code_name(e.error_code));
  check_bytes(encode_emcy(e), 0x082, {0x10, 0x23, 0x03, 1, 2, 3, 4, 5});
  CHECK_FALSE(decode_emcy(frame(0x082, {0x10, 0x23, 0x03}), e));
  CHECK_FALSE(decode_emcy(frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), e));  // that is SYNC's COB-ID
}

TEST(CanOpenCodec, ExpeditedSdoBytesAsInCiA301) {
  // Write 0x1017:00 = 1000 ms (UNSIGNED16) to node 4: 2B 17 10 00 E8 03 00 00 on 0x604.
  SdoMessage w{SdoKind::download_request, 0x1017, 0, 1000, 2};
  check_bytes(encode_sdo(w, 4), 0x604, {0x2B, 0x17, 0x10, 0x00, 0xE8, 0x03, 0x00, 0x00});
  // Its confirmation: 60 17 10 00 ... on 0x584.
  SdoMessage m;
  std::uint8_t node = 0;
  CHECK(decode_sdo(frame(0x584, {0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0}), true, m, node));
  CHECK(m.kind == SdoKind::download_response);
  CHECK_EQUAL(4, node);
  // Read 0x1000: 40 00 10 00 on 0x601; answer 43 00 10 00 92 01 02 00 (CiA 402 servo).
  check_bytes(encode_sdo({SdoKind::upload_request, 0x1000, 0, 0, 0}, 1), 0x601, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0});
  CHECK(decode_sdo(frame(0x581, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}), true, m, node));
  CHECK(m.kind == SdoKind::upload_response);
  CHECK_EQUAL(4, m.size);
  CHECK_EQUAL(0x00020192u, m.value);
  // One byte (0x4F): the unused bytes are not data.
  CHECK(decode_sdo(frame(0x581, {0x4F, 0x61, 0x60, 0x00, 0x0A, 0xFF, 0xFF, 0xFF}), true, m, node));
  CHECK_EQUAL(1, m.size);
  CHECK_EQUAL(10u, m.value);
  // Abort 0x06020000 (no object) for 0x2000:00: 80 00 20 00 00 00 02 06.
  check_bytes(encode_sdo({SdoKind::abort, 0x2000, 0, sdo_abort::no_object, 0}, 1), 0x601,
              {0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06});
  // The server's abort goes on its own COB-ID, 0x580 + node.
  CHECK_EQUAL(0x581u, encode_sdo({SdoKind::abort, 0x2000, 0, sdo_abort::no_object, 0}, 1, true).id);
  CHECK(decode_sdo(frame(0x581, {0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06}), true, m, node));
  CHECK(m.kind == SdoKind::abort);
  CHECK_EQUAL(sdo_abort::no_object, m.value);
  STRCMP_EQUAL("object does not exist in the object dictionary", sdo_abort_text(m.value));
  // A segmented download initiate (0x21) and a block command (0xC0) are refused; so is DLC 7.
  CHECK_FALSE(decode_sdo(frame(0x601, {0x21, 0x00, 0x10, 0x00, 8, 0, 0, 0}), false, m, node));
  CHECK_FALSE(decode_sdo(frame(0x601, {0xC0, 0x00, 0x10, 0x00, 0, 0, 0, 0}), false, m, node));
  CHECK_FALSE(decode_sdo(frame(0x601, {0x40, 0x00, 0x10, 0x00, 0, 0, 0}), false, m, node));
  // A request seen by the client side is not a response.
  CHECK_FALSE(decode_sdo(frame(0x601, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), true, m, node));
}

TEST_GROUP(Cia402){};

TEST(Cia402, StatuswordTable30) {
  using cia402::State;
  // Statuswords as drives send them (remote and voltage bits set where a live drive sets them).
  CHECK(cia402::decode_statusword(0x0000) == State::not_ready_to_switch_on);
  CHECK(cia402::decode_statusword(0x0250) == State::switch_on_disabled);
  CHECK(cia402::decode_statusword(0x0231) == State::ready_to_switch_on);
  CHECK(cia402::decode_statusword(0x0233) == State::switched_on);
  CHECK(cia402::decode_statusword(0x1237) == State::operation_enabled);
  CHECK(cia402::decode_statusword(0x0217) == State::quick_stop_active);
  CHECK(cia402::decode_statusword(0x021F) == State::fault_reaction_active);
  CHECK(cia402::decode_statusword(0x0218) == State::fault);
  CHECK(cia402::decode_statusword(0x0021) == State::ready_to_switch_on);
  CHECK(cia402::decode_statusword(0x0003) == State::unknown);  // switched on without ready: no state
  for (int s = 0; s < static_cast<int>(State::unknown); ++s)
    CHECK(cia402::decode_statusword(cia402::encode_statusword(static_cast<State>(s))) == static_cast<State>(s));
}

TEST(Cia402, MasterCommandsWalkTheDeviceToOperationEnabledAndBack) {
  using cia402::State;
  State s = State::switch_on_disabled;
  int steps = 0;
  while (s != State::operation_enabled && steps < 10) {
    const std::uint16_t c = cia402::next_controlword(s, State::operation_enabled, false);
    s = cia402::device_transition(s, cia402::decode_controlword(c, s));
    ++steps;
  }
  CHECK(s == State::operation_enabled);
  CHECK_EQUAL(3, steps);  // shutdown, switch on, enable operation (transitions 2, 3, 4)
  // Quick stop from operation enabled: transition 11.
  CHECK(cia402::device_transition(s, cia402::decode_controlword(cia402::cw::cmd_quick_stop, s)) ==
        State::quick_stop_active);
  // Disable voltage wins over every other bit (table 7: xxxx xx0x).
  CHECK(cia402::decode_controlword(0x000D, s) == cia402::Command::disable_voltage);
  CHECK(cia402::device_transition(s, cia402::Command::disable_voltage) == State::switch_on_disabled);
  // 0x0007 is switch on from ready, but disable operation from enabled (5).
  CHECK(cia402::decode_controlword(0x0007, State::operation_enabled) == cia402::Command::disable_operation);
  CHECK(cia402::device_transition(State::operation_enabled, cia402::Command::disable_operation) == State::switched_on);
  // Fault: only the reset edge leaves it.
  CHECK_EQUAL(cia402::cw::cmd_fault_reset, cia402::next_controlword(State::fault, State::operation_enabled, true));
  CHECK_EQUAL(0, cia402::next_controlword(State::fault, State::operation_enabled, false));
  CHECK(cia402::device_transition(State::fault, cia402::Command::enable_operation) == State::fault);
}

TEST_GROUP(Pdo){};

TEST(Pdo, DefaultTpdo1PacksLittleEndianInMappingOrder) {
  // statusword 0x1237, position -2 counts, torque actual -1000 per mille.
  const std::uint32_t values[3] = {0x1237, static_cast<std::uint32_t>(-2), static_cast<std::uint16_t>(-1000)};
  const CanFrame f = pack_pdo(kTpdo1Full, 0x181, values);
  check_bytes(f, 0x181, {0x37, 0x12, 0xFE, 0xFF, 0xFF, 0xFF, 0x18, 0xFC});
  std::uint32_t back[3] = {};
  CHECK(unpack_pdo(kTpdo1Full, f, back));
  CHECK_EQUAL(0x1237u, back[0]);
  CHECK_EQUAL(-2, as_signed(back[1], 32));
  CHECK_EQUAL(-1000, as_signed(back[2], 16));
  CanFrame short_frame = f;
  short_frame.dlc = 6;
  CHECK_FALSE(unpack_pdo(kTpdo1Full, short_frame, back));  // CiA 301: not processed
  CHECK(unpack_pdo(kTpdo1Lean, short_frame, back));
  CHECK_EQUAL(8, kTpdo1Full.bytes());
  CHECK_EQUAL(6, kTpdo1Lean.bytes());
  CHECK_EQUAL(4, kRpdo1.bytes());
  PdoMapping too_long{3, {map_entry(0x6064, 0, 32), map_entry(0x606C, 0, 32), map_entry(0x6041, 0, 16)}};
  CHECK_FALSE(too_long.valid());
}

TEST_GROUP(JointMap){};

TEST(JointMap, ConversionsQuantizeToTheNearestCountAndSaturate) {
  JointChannel c;
  c.node = 1;
  c.sign = -1;
  c.gear_ratio = 100.0;
  c.counts_per_turn = 1u << 17;
  c.rated_torque = 0.5;
  c.max_torque_per_mille = 400;
  const double count = 2.0 * osftde::kPi / (131072.0 * 100.0);
  CHECK_EQUAL(-1000, position_counts(c, 1000.4 * count));
  DOUBLES_EQUAL(1000.0 * count, joint_position(c, -1000), 1e-18);
  CHECK_EQUAL(2147483647, position_counts(c, -1e9));  // saturates, does not wrap
  // 0.05 N m per per-mille unit at the joint; 12.34 N m -> 247 (sign -1 -> -247).
  CHECK_EQUAL(-247, torque_per_mille(c, 12.34));
  DOUBLES_EQUAL(12.35, joint_torque(c, -247), 1e-12);
  CHECK_EQUAL(-400, torque_per_mille(c, 1e6));  // the drive's 0x6072 limit
  CHECK_EQUAL(0, torque_per_mille(c, NAN));
  DOUBLES_EQUAL(20.0, c.torque_limit(), 1e-12);
  CHECK(validate(c) == JointMapError::ok);
  JointChannel two[2] = {c, c};
  int bad = -1;
  CHECK(validate_map(two, 2, 1, bad) == JointMapError::duplicate_node);
  CHECK_EQUAL(1, bad);
  two[1].bus = 1;
  CHECK(validate_map(two, 2, 2, bad) == JointMapError::ok);
  CHECK(validate_map(two, 2, 1, bad) == JointMapError::bad_bus);
  c.gear_ratio = 0.0;
  CHECK(validate(c) == JointMapError::bad_gear_ratio);
}

TEST_GROUP(BusLoad){};

TEST(BusLoad, WorstCaseFrameLengthsCountedBitByBit) {
  // SOF 1 + identifier 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 + data 8n + CRC 15 =
  // 34 + 8n stuffable bits; + CRC delimiter, ACK slot, ACK delimiter 3 + EOF 7
  // + intermission 3 = 47 + 8n; worst case a stuff bit after the first 5 and
  // then every 4 bits: floor((34 + 8n - 1) / 4).
  CHECK_EQUAL(55, worst_case_frame_bits(0));   // SYNC: 47 + 8
  CHECK_EQUAL(65, worst_case_frame_bits(1));   // heartbeat
  CHECK_EQUAL(95, worst_case_frame_bits(4));
  CHECK_EQUAL(135, worst_case_frame_bits(8));  // the classic figure for a full frame
  BusLoadInput in;
  in.nodes = 3;
  in.heartbeat_period = 0.0;
  const BusLoad full = bus_load(in);  // 55 + 3 (95 + 135 + 95)
  CHECK_EQUAL(1030, full.bits_per_cycle);
  CHECK_FALSE(full.fits());
  DOUBLES_EQUAL(1e6 / 1030.0, full.max_rate_hz, 1e-9);
  in.tpdo_bytes[0] = 6;  // lean TPDO1: 115 bits
  CHECK_EQUAL(55 + 3 * (95 + 115 + 95), bus_load(in).bits_per_cycle);
  CHECK(bus_load(in).fits());
}

namespace {
// A CanIface that is never used: the master refuses its configuration first.
class NoBus final : public CanIface {
 public:
  CanResult send(const CanFrame&, TimeNs) override { return CanResult::error; }
  CanResult receive(CanFrame&, TimeNs) override { return CanResult::timeout; }
  bool set_filters(const CanFilter*, std::size_t) override { return true; }
  CanBusState state() const override { return CanBusState::error_active; }
  const CanStats& stats() const override { return stats_; }
  TimeNs now() const override { return 0; }
  CanStats stats_{};
};
}  // namespace

TEST(BusLoad, MasterRefusesAnExchangeThatDoesNotFitAndSaysByHowMuch) {
  NoBus bus;
  CanIface* ifaces[1] = {&bus};
  MasterConfig cfg;
  cfg.drives = 3;
  for (int i = 0; i < 3; ++i) cfg.channel[static_cast<std::size_t>(i)].node = static_cast<std::uint8_t>(i + 1);
  CanOpenMaster master(ifaces, cfg);
  CHECK(master.error() == MasterError::bus_overload);
  CHECK(master.bring_up(0) == BringUp::failed);
  STRCMP_CONTAINS("over", master.error_text());
  STRCMP_CONTAINS("bus 0: 3 drives need 1030 bits", master.error_text());
  cfg.lean_tpdo1 = true;
  CanOpenMaster lean(ifaces, cfg);
  CHECK(lean.error() == MasterError::none);
  cfg.channel[2].node = 1;
  CanOpenMaster duplicate(ifaces, cfg);
  CHECK(duplicate.error() == MasterError::invalid_config);
  STRCMP_CONTAINS("joint 2", duplicate.error_text());
}

TEST_GROUP(MasterSteps){};

TEST(MasterSteps, EveryStepCheckAndErrorHasItsOwnName) {
  // The bring-up's check kinds (0..7 were the magic numbers of the step table).
  const char* seen[9] = {};
  for (int c = 0; c <= 8; ++c) {
    const char* name = to_string(static_cast<StepCheck>(c));
    CHECK_TEXT(std::strcmp(name, "?") != 0, "a check without a name");
    for (int k = 0; k < c; ++k) CHECK_TEXT(std::strcmp(seen[k], name) != 0, name);
    seen[c] = name;
  }
  STRCMP_EQUAL("mode_display", to_string(StepCheck::mode_display));
  STRCMP_EQUAL("?", to_string(static_cast<StepCheck>(9)));
  for (int e = 0; e <= static_cast<int>(MasterError::send_failed); ++e)
    CHECK(std::strcmp(to_string(static_cast<MasterError>(e)), "?") != 0);
}
