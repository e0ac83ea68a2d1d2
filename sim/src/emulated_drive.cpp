#include "osftde/sim/emulated_drive.hpp"

#include <cmath>
#include <limits>

namespace osftde::sim {

namespace co = hal::canopen;
namespace cia = hal::cia402;
using co::DataType;
using hal::CanFrame;
using hal::TimeNs;

const char* to_string(Access a) {
  switch (a) {
    case Access::ro: return "ro";
    case Access::wo: return "wo";
    case Access::rw: return "rw";
    case Access::constant: return "const";
  }
  return "?";
}

namespace {

constexpr DataType kU8 = DataType::unsigned8, kU16 = DataType::unsigned16, kU32 = DataType::unsigned32,
                   kI8 = DataType::integer8, kI16 = DataType::integer16, kI32 = DataType::integer32,
                   kStr = DataType::visible_string;
constexpr Access kRo = Access::ro, kRw = Access::rw, kWo = Access::wo, kConst = Access::constant;
// Not a CiA-assigned vendor ID ("OSFT"): an emulator must not claim a real vendor's.
constexpr std::uint32_t kVendorId = 0x4F534654;
constexpr TimeNs kTxTimeout = hal::kNsPerMs;            // a send may wait this long for a full queue
constexpr TimeNs kFaultReactionTime = hal::kNsPerMs;    // fault reaction active -> fault (14) at the latest
constexpr TimeNs kNever = std::numeric_limits<TimeNs>::max();

constexpr ObjectEntry obj(std::uint16_t index, std::uint8_t sub, DataType t, Access a, bool mappable, std::uint32_t def,
                          const char* name, DefaultFrom from = DefaultFrom::fixed) {
  ObjectEntry e;
  e.index = index;
  e.subindex = sub;
  e.type = t;
  e.access = a;
  e.pdo_mappable = mappable;
  e.value = def;
  e.default_value = def;
  e.default_from = from;
  e.name = name;
  return e;
}

constexpr std::uint32_t text_length(const char* t) {
  std::uint32_t n = 0;
  while (t[n] != '\0') ++n;
  return n;
}

// A VISIBLE_STRING object: its value (and default) is its length, its bytes are kept apart.
constexpr ObjectEntry text(std::uint16_t index, std::uint8_t sub, Access a, const char* def, const char* name) {
  ObjectEntry e = obj(index, sub, kStr, a, false, text_length(def), name);
  e.text = def;
  return e;
}

// The object dictionary (CiA 301 communication area, CiA 402 drive profile),
// sorted by index and sub-index. Defaults: CiA 301/402 where they give one;
// the PDOs default to the firmware's mapping (pdo.hpp: RPDO1 controlword +
// target torque, TPDO1 statusword + position + torque, TPDO2 velocity), all
// synchronous (transmission type 1). The joint-map objects (0x6072, 0x6076,
// 0x608F:1) are set per joint by configure(); the table, and the EDS, carry
// the paper arm's joint 1 (robot_joint_maps.hpp).
constexpr std::array<ObjectEntry, EmulatedDrive::kObjectCount> kObjects = {{
    obj(0x1000, 0, kU32, kRo, false, co::kDeviceTypeServoDrive, "Device type"),
    obj(0x1001, 0, kU8, kRo, true, 0, "Error register"),
    obj(0x1006, 0, kU32, kRw, false, 0, "Communication cycle period"),
    text(0x1008, 0, kConst, kDeviceName, "Manufacturer device name"),
    text(0x1009, 0, kConst, kHardwareVersion, "Manufacturer hardware version"),
    text(0x100A, 0, kConst, kSoftwareVersion, "Manufacturer software version"),
    obj(0x1016, 0, kU8, kRo, false, 1, "Highest sub-index supported"),
    obj(0x1016, 1, kU32, kRw, false, 0, "Consumer heartbeat time 1"),
    obj(0x1017, 0, kU16, kRw, false, 0, "Producer heartbeat time"),
    obj(0x1018, 0, kU8, kRo, false, 1, "Highest sub-index supported"),
    obj(0x1018, 1, kU32, kRo, false, kVendorId, "Vendor-ID"),
    obj(0x1400, 0, kU8, kRo, false, 5, "Highest sub-index supported"),
    obj(0x1400, 1, kU32, kRw, false, 0x200, "COB-ID used by RPDO", DefaultFrom::node_id),
    obj(0x1400, 2, kU8, kRw, false, co::kPdoSynchronous, "Transmission type"),
    obj(0x1400, 5, kU16, kRw, false, 0, "Event-timer"),
    obj(0x1600, 0, kU8, kRw, false, co::kRpdo1.count, "Number of mapped application objects in PDO"),
    obj(0x1600, 1, kU32, kRw, false, co::kRpdo1.entries[0], "Application object 1"),
    obj(0x1600, 2, kU32, kRw, false, co::kRpdo1.entries[1], "Application object 2"),
    obj(0x1600, 3, kU32, kRw, false, 0, "Application object 3"),
    obj(0x1600, 4, kU32, kRw, false, 0, "Application object 4"),
    obj(0x1600, 5, kU32, kRw, false, 0, "Application object 5"),
    obj(0x1600, 6, kU32, kRw, false, 0, "Application object 6"),
    obj(0x1600, 7, kU32, kRw, false, 0, "Application object 7"),
    obj(0x1600, 8, kU32, kRw, false, 0, "Application object 8"),
    obj(0x1800, 0, kU8, kRo, false, 2, "Highest sub-index supported"),
    obj(0x1800, 1, kU32, kRw, false, 0x180, "COB-ID used by TPDO", DefaultFrom::node_id),
    obj(0x1800, 2, kU8, kRw, false, co::kPdoSynchronous, "Transmission type"),
    obj(0x1801, 0, kU8, kRo, false, 2, "Highest sub-index supported"),
    obj(0x1801, 1, kU32, kRw, false, 0x280, "COB-ID used by TPDO", DefaultFrom::node_id),
    obj(0x1801, 2, kU8, kRw, false, co::kPdoSynchronous, "Transmission type"),
    obj(0x1A00, 0, kU8, kRw, false, co::kTpdo1Full.count, "Number of mapped application objects in PDO"),
    obj(0x1A00, 1, kU32, kRw, false, co::kTpdo1Full.entries[0], "Application object 1"),
    obj(0x1A00, 2, kU32, kRw, false, co::kTpdo1Full.entries[1], "Application object 2"),
    obj(0x1A00, 3, kU32, kRw, false, co::kTpdo1Full.entries[2], "Application object 3"),
    obj(0x1A00, 4, kU32, kRw, false, 0, "Application object 4"),
    obj(0x1A00, 5, kU32, kRw, false, 0, "Application object 5"),
    obj(0x1A00, 6, kU32, kRw, false, 0, "Application object 6"),
    obj(0x1A00, 7, kU32, kRw, false, 0, "Application object 7"),
    obj(0x1A00, 8, kU32, kRw, false, 0, "Application object 8"),
    obj(0x1A01, 0, kU8, kRw, false, co::kTpdo2.count, "Number of mapped application objects in PDO"),
    obj(0x1A01, 1, kU32, kRw, false, co::kTpdo2.entries[0], "Application object 1"),
    obj(0x1A01, 2, kU32, kRw, false, 0, "Application object 2"),
    obj(0x1A01, 3, kU32, kRw, false, 0, "Application object 3"),
    obj(0x1A01, 4, kU32, kRw, false, 0, "Application object 4"),
    obj(0x1A01, 5, kU32, kRw, false, 0, "Application object 5"),
    obj(0x1A01, 6, kU32, kRw, false, 0, "Application object 6"),
    obj(0x1A01, 7, kU32, kRw, false, 0, "Application object 7"),
    obj(0x1A01, 8, kU32, kRw, false, 0, "Application object 8"),
    obj(kFaultInjectionObject, 0, kU16, kWo, false, 0, "Fault injection (error code)"),
    text(kJointLabelObject, 0, kRw, "joint", "Joint label"),
    obj(0x6007, 0, kI16, kRw, false, 1, "Abort connection option code"),
    obj(0x6040, 0, kU16, kRw, true, 0, "Controlword"),
    obj(0x6041, 0, kU16, kRo, true, 0, "Statusword"),
    obj(0x605A, 0, kI16, kRw, false, 2, "Quick stop option code"),
    obj(0x6060, 0, kI8, kRw, true, 0, "Modes of operation"),
    obj(0x6061, 0, kI8, kRo, true, 0, "Modes of operation display"),
    obj(0x6064, 0, kI32, kRo, true, 0, "Position actual value"),
    obj(0x606C, 0, kI32, kRo, true, 0, "Velocity actual value"),
    obj(0x6071, 0, kI16, kRw, true, 0, "Target torque"),
    obj(0x6072, 0, kU16, kRw, true, 3000, "Max torque", DefaultFrom::joint_map),
    obj(0x6076, 0, kU32, kRo, false, 100, "Motor rated torque", DefaultFrom::joint_map),
    obj(0x6077, 0, kI16, kRo, true, 0, "Torque actual value"),
    obj(0x608F, 0, kU8, kRo, false, 2, "Highest sub-index supported"),
    obj(0x608F, 1, kU32, kRo, false, 1u << 17, "Encoder increments", DefaultFrom::joint_map),
    obj(0x608F, 2, kU32, kRo, false, 1, "Motor revolutions"),
    obj(0x60C2, 0, kU8, kRo, false, 2, "Highest sub-index supported"),
    obj(0x60C2, 1, kU8, kRw, false, 1, "Interpolation time period value"),
    obj(0x60C2, 2, kI8, kRw, false, 0xFD, "Interpolation time index"),  // 10^-3 s: 1 ms
    obj(0x6502, 0, kU32, kRo, false, co::kSupportsCst, "Supported drive modes"),
}};

constexpr bool sorted(const std::array<ObjectEntry, EmulatedDrive::kObjectCount>& t) {
  for (std::size_t i = 1; i < t.size(); ++i) {
    const std::uint32_t a = static_cast<std::uint32_t>(t[i - 1].index) << 8 | t[i - 1].subindex;
    const std::uint32_t b = static_cast<std::uint32_t>(t[i].index) << 8 | t[i].subindex;
    if (a >= b) return false;
  }
  return true;
}
static_assert(sorted(kObjects), "the dictionary is sorted and has no duplicates");

constexpr bool texts_fit(const std::array<ObjectEntry, EmulatedDrive::kObjectCount>& t) {
  int n = 0;
  for (const ObjectEntry& e : t) {
    if (e.type != DataType::visible_string) continue;
    if (e.text == nullptr || e.value > kMaxTextBytes) return false;
    ++n;
  }
  return n == kTextObjects;
}
static_assert(texts_fit(kObjects), "every string has a default that fits, and its storage");

constexpr std::uint32_t type_mask(DataType t) {
  return co::size_of(t) >= 4 ? 0xFFFFFFFFu : (1u << (8 * co::size_of(t))) - 1u;
}
constexpr bool is_signed(DataType t) {
  return t == DataType::integer8 || t == DataType::integer16 || t == DataType::integer32;
}

// Error register 0x1001 bits (CiA 301 7.5.2.2) of an EMCY error code.
std::uint8_t error_register_bits(std::uint16_t code) {
  std::uint8_t r = 0x01;  // generic
  switch (code >> 12) {
    case 0x2: r |= 0x02; break;  // current
    case 0x3: r |= 0x04; break;  // voltage
    case 0x4: r |= 0x08; break;  // temperature
    case 0x8: r |= 0x10; break;  // communication
    default: break;
  }
  return r;
}

bool is_pdo_comm(std::uint16_t index) { return index == 0x1400 || index == 0x1800 || index == 0x1801; }
bool is_pdo_map(std::uint16_t index) { return index == 0x1600 || index == 0x1A00 || index == 0x1A01; }

}  // namespace

// ---- Configuration ------------------------------------------------------

bool EmulatedDrive::configure(const co::JointChannel& channel, const DriveParameters& parameters, hal::CanIface* bus) {
  if (co::validate(channel) != co::JointMapError::ok || bus == nullptr) return false;
  channel_ = channel;
  parameters_ = parameters;
  bus_ = bus;
  od_ = kObjects;
  for (ObjectEntry& e : od_) {
    if (e.default_from == DefaultFrom::node_id) e.default_value += channel_.node;
    if (e.index == co::od::max_torque) e.default_value = channel_.max_torque_per_mille;
    if (e.index == co::od::rated_torque) e.default_value = static_cast<std::uint32_t>(std::lround(channel_.rated_torque * 1000.0));
    if (e.index == co::od::encoder_increments && e.subindex == 1) e.default_value = channel_.counts_per_turn;
    e.value = e.default_value;
  }
  s_error_register_ = find(co::od::error_register, 0);
  s_controlword_ = find(co::od::controlword, 0);
  s_statusword_ = find(co::od::statusword, 0);
  s_mode_ = find(co::od::modes_of_operation, 0);
  s_mode_display_ = find(co::od::modes_of_operation_display, 0);
  s_position_ = find(co::od::position_actual, 0);
  s_velocity_ = find(co::od::velocity_actual, 0);
  s_target_torque_ = find(co::od::target_torque, 0);
  s_max_torque_ = find(co::od::max_torque, 0);
  s_torque_actual_ = find(co::od::torque_actual, 0);
  s_quick_stop_option_ = find(co::od::quick_stop_option, 0);
  s_abort_option_ = find(co::od::abort_connection_option, 0);
  s_producer_ = find(co::od::producer_heartbeat_time, 0);
  s_consumer_ = find(co::od::consumer_heartbeat_time, 1);
  s_rpdo_timer_ = find(co::od::rpdo_communication, 5);
  int k = 0;
  for (std::size_t i = 0; i < od_.size(); ++i)
    if (od_[i].type == DataType::visible_string) text_slot_[static_cast<std::size_t>(k++)] = static_cast<int>(i);
  load_defaults(false);
  return true;
}

int EmulatedDrive::text_of(int slot) const {
  for (int k = 0; k < kTextObjects; ++k)
    if (text_slot_[static_cast<std::size_t>(k)] == slot) return k;
  return -1;
}

std::uint32_t EmulatedDrive::write_text(int slot, const std::uint8_t* bytes, std::size_t length) {
  const int k = text_of(slot);
  if (k < 0) return co::sdo_abort::general;
  if (length > kMaxTextBytes) return co::sdo_abort::length_too_high;
  auto& t = text_[static_cast<std::size_t>(k)];
  t.fill(0);
  for (std::size_t i = 0; i < length; ++i) t[i] = bytes[i];
  set(slot, static_cast<std::uint32_t>(length));
  return 0;
}

int EmulatedDrive::read_text(std::uint16_t index, std::uint8_t subindex, char* out, std::size_t capacity) const {
  const int s = find(index, subindex);
  const int k = s < 0 ? -1 : text_of(s);
  if (k < 0) return -1;
  const std::size_t n = get(s);
  for (std::size_t i = 0; i < n && i < capacity; ++i)
    out[i] = static_cast<char>(text_[static_cast<std::size_t>(k)][i]);
  return static_cast<int>(n);
}

int EmulatedDrive::find(std::uint16_t index, std::uint8_t sub) const {
  for (std::size_t i = 0; i < od_.size(); ++i)
    if (od_[i].index == index && od_[i].subindex == sub) return static_cast<int>(i);
  return -1;
}

bool EmulatedDrive::index_exists(std::uint16_t index) const {
  for (const ObjectEntry& e : od_)
    if (e.index == index) return true;
  return false;
}

std::int32_t EmulatedDrive::get_signed(int slot) const {
  const ObjectEntry& e = od_[static_cast<std::size_t>(slot)];
  return is_signed(e.type) ? co::as_signed(e.value, 8 * co::size_of(e.type)) : static_cast<std::int32_t>(e.value);
}

const ObjectEntry* EmulatedDrive::objects(std::size_t& count) const {
  count = od_.size();
  return od_.data();
}

const ObjectEntry* EmulatedDrive::object_table(std::size_t& count) {
  count = kObjects.size();
  return kObjects.data();
}

bool EmulatedDrive::read_object(std::uint16_t index, std::uint8_t subindex, std::uint32_t& value) const {
  const int s = find(index, subindex);
  if (s < 0) return false;
  value = get(s);
  return true;
}

void EmulatedDrive::load_defaults(bool communication_only) {
  for (std::size_t i = 0; i < od_.size(); ++i) {
    ObjectEntry& e = od_[i];
    if (communication_only && (e.index < 0x1000 || e.index > 0x1FFF)) continue;
    e.value = e.default_value;
    if (e.text != nullptr)
      write_text(static_cast<int>(i), reinterpret_cast<const std::uint8_t*>(e.text), e.default_value);
  }
  transfer_ = SdoTransfer{};
  rebuild_pdos();
}

void EmulatedDrive::rebuild_pdos() {
  auto build = [this](std::uint16_t comm, std::uint16_t map, PdoRuntime& p) {
    p = PdoRuntime{};
    const std::uint32_t cob = get(find(comm, 1));
    p.cob_id = cob & 0x7FF;
    p.transmission_type = static_cast<std::uint8_t>(get(find(comm, 2)));
    p.mapping.count = static_cast<std::uint8_t>(get(find(map, 0)));
    for (int i = 0; i < p.mapping.count; ++i) {
      const std::uint32_t e = get(find(map, static_cast<std::uint8_t>(i + 1)));
      const int s = find(co::entry_index(e), co::entry_subindex(e));
      if (s < 0) return;  // not valid: cannot happen through the SDO checks
      p.mapping.entries[static_cast<std::size_t>(i)] = e;
      p.slot[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(s);
    }
    p.valid = (cob & co::kPdoCobIdInvalid) == 0 && p.mapping.count > 0 && p.mapping.valid();
  };
  build(co::od::rpdo_communication, co::od::rpdo_mapping, rpdo_);
  rpdo_pending_ = false;
  for (int k = 0; k < kTpdos; ++k) {
    build(static_cast<std::uint16_t>(co::od::tpdo_communication + k), static_cast<std::uint16_t>(co::od::tpdo_mapping + k),
          tpdo_[static_cast<std::size_t>(k)]);
    tpdo_sync_count_[static_cast<std::size_t>(k)] = 0;
    delayed_count_[static_cast<std::size_t>(k)] = 0;
    delayed_head_[static_cast<std::size_t>(k)] = 0;
  }
}

// ---- Power, NMT ---------------------------------------------------------

void EmulatedDrive::power_on(TimeNs now, double q) {
  now_ = now;
  q_ = q_hold_ = q_quick_stop_ = q;
  qd_ = 0.0;
  load_defaults(false);
  applied_controlword_ = 0;
  torque_limited_ = false;
  state_ = cia::State::not_ready_to_switch_on;  // 0: power on, self test
  enter(cia::State::switch_on_disabled);          // 1: self test done, brake holds
  boot_up();
}

void EmulatedDrive::boot_up() {
  nmt_ = co::NmtState::boot_up;
  transmit(co::encode_heartbeat({channel_.node, co::NmtState::boot_up}), counters_.tx_heartbeat);
  nmt_ = co::NmtState::pre_operational;
  const std::uint32_t ms = get(s_producer_);
  next_heartbeat_ = now_ + static_cast<TimeNs>(ms) * hal::kNsPerMs;
  consumer_armed_ = false;
  rpdo_armed_ = false;
  rpdo_pending_ = false;
  for (int k = 0; k < kTpdos; ++k) {
    tpdo_sync_count_[static_cast<std::size_t>(k)] = 0;
    delayed_count_[static_cast<std::size_t>(k)] = 0;
  }
  set(s_statusword_, statusword());
}

void EmulatedDrive::leave_operational() {
  if (nmt_ != co::NmtState::operational) return;
  rpdo_armed_ = false;
  rpdo_pending_ = false;
  // The drive loses its process data: the same reaction as a lost connection.
  if (state_ == cia::State::operation_enabled) abort_connection_reaction();
}

void EmulatedDrive::handle_nmt(const co::NmtFrame& m) {
  switch (m.command) {
    case co::NmtCommand::start:
      if (nmt_ != co::NmtState::operational) {
        nmt_ = co::NmtState::operational;
        for (auto& c : tpdo_sync_count_) c = 0;
      }
      break;
    case co::NmtCommand::stop:
      leave_operational();
      nmt_ = co::NmtState::stopped;
      transfer_ = SdoTransfer{};  // no SDO in stopped: an open transfer is gone
      break;
    case co::NmtCommand::enter_pre_operational:
      leave_operational();
      nmt_ = co::NmtState::pre_operational;
      break;
    case co::NmtCommand::reset_node:
      // A reboot: every object to its default, the state machine restarts
      // (0, 1) with the brake engaged where the joint is.
      if (live()) q_hold_ = q_;
      load_defaults(false);
      applied_controlword_ = 0;
      state_ = cia::State::switch_on_disabled;
      boot_up();
      break;
    case co::NmtCommand::reset_communication:
      leave_operational();
      load_defaults(true);
      boot_up();
      break;
  }
}

// ---- Frames -------------------------------------------------------------

bool EmulatedDrive::handle_frame(const CanFrame& f, TimeNs now) {
  now_ = now;
  const std::uint8_t node = channel_.node;
  bool mine = false;
  enum class Kind { nmt, sdo, rpdo, heartbeat } kind = Kind::nmt;
  co::NmtFrame nmt;
  if (f.id == static_cast<std::uint32_t>(co::Function::nmt)) {
    if (!co::decode_nmt(f, nmt) || (nmt.node != 0 && nmt.node != node)) return false;
    mine = true;
    kind = Kind::nmt;
  } else if (f.id == co::cob_id(co::Function::sdo_rx, node)) {
    mine = true;
    kind = Kind::sdo;
  } else if (rpdo_.valid && f.id == rpdo_.cob_id) {
    mine = true;
    kind = Kind::rpdo;
  } else if (co::node_of(co::Function::heartbeat, f.id) != 0) {
    const std::uint32_t c = get(s_consumer_);
    const std::uint8_t producer = static_cast<std::uint8_t>(c >> 16);
    if (producer == 0 || (c & 0xFFFF) == 0 || co::node_of(co::Function::heartbeat, f.id) != producer) return false;
    mine = true;
    kind = Kind::heartbeat;
  }
  if (!mine) return false;
  if (bus_off_) {
    ++counters_.rx_ignored;
    return true;
  }
  switch (kind) {
    case Kind::nmt:
      ++counters_.rx_nmt;
      handle_nmt(nmt);
      break;
    case Kind::sdo:
      ++counters_.rx_sdo;
      if (nmt_ == co::NmtState::pre_operational || nmt_ == co::NmtState::operational) {
        handle_sdo(f);
      } else {
        ++counters_.rx_ignored;
      }
      break;
    case Kind::rpdo:
      if (nmt_ == co::NmtState::operational && !f.rtr) {
        handle_rpdo(f);
      } else {
        ++counters_.rx_ignored;
      }
      break;
    case Kind::heartbeat: {
      co::Heartbeat hb;
      if (!co::decode_heartbeat(f, hb)) {
        ++counters_.rx_ignored;
        break;
      }
      ++counters_.rx_heartbeat;
      consumer_armed_ = true;  // armed by the first heartbeat
      consumer_last_ = now;
      break;
    }
  }
  return true;
}

void EmulatedDrive::handle_rpdo(const CanFrame& f) {
  std::array<std::uint32_t, 8> v{};
  if (!co::unpack_pdo(rpdo_.mapping, f, v.data())) {
    // CiA 301 7.4.8: a PDO whose length does not match its mapping is not processed.
    ++counters_.rpdo_length_errors;
    raise_error(co::emcy_code::pdo_length, false);
    return;
  }
  ++counters_.rx_rpdo;
  rpdo_values_ = v;
  rpdo_pending_ = true;
  rpdo_armed_ = true;  // the deadline is armed by the first RPDO
  rpdo_last_ = now_;
}

void EmulatedDrive::latch_rpdo() {
  if (!rpdo_pending_) return;
  rpdo_pending_ = false;
  for (int i = 0; i < rpdo_.mapping.count; ++i) {
    const int s = rpdo_.slot[static_cast<std::size_t>(i)];
    const std::uint32_t v = rpdo_values_[static_cast<std::size_t>(i)] & type_mask(od_[static_cast<std::size_t>(s)].type);
    if (check_value(s, v) != 0) {
      ++counters_.rpdo_value_errors;
      continue;
    }
    set(s, v);
  }
}

// ---- SDO server ---------------------------------------------------------

// CiA 301 7.2.4.3: byte 0 of an SDO frame is the command, its bits 7..5 the
// command specifier. What the server receives: 0 download segment, 1
// initiate download (bit 1 e: expedited), 2 initiate upload, 3 upload
// segment, 4 abort; 5 and 6 are block transfers (not supported).
namespace {
constexpr std::uint8_t kSdoDownloadSegment = 0, kSdoInitiateDownload = 1, kSdoInitiateUpload = 2,
                       kSdoUploadSegment = 3, kSdoAbort = 4;
constexpr std::uint8_t kSdoExpedited = 0x02, kSdoSizeIndicated = 0x01, kSdoToggle = 0x10, kSdoLast = 0x01;
}  // namespace

void EmulatedDrive::handle_sdo(const CanFrame& f) {
  const bool whole = f.dlc == 8 && !f.rtr;
  const std::uint8_t cs = f.data[0] >> 5;
  if (whole && (cs == kSdoDownloadSegment || cs == kSdoUploadSegment ||
                (cs == kSdoInitiateDownload && (f.data[0] & kSdoExpedited) == 0))) {
    sdo_segmented(f);
    return;
  }
  // A client abort ends the open transfer; so does a new initiate (the client gave the old one up).
  if (whole && (cs == kSdoAbort || cs == kSdoInitiateDownload || cs == kSdoInitiateUpload)) transfer_ = SdoTransfer{};
  co::SdoMessage m;
  std::uint8_t node = 0;
  co::SdoMessage reply;
  if (!co::decode_sdo(f, false, m, node)) {
    // Block transfers, unknown command specifiers, reserved bits, a DLC other than 8.
    // The abort names the object the request named, if its bytes were sent (DLC >= 4;
    // bytes past the DLC are not part of the frame), else object 0x0000:00.
    reply.kind = co::SdoKind::abort;
    reply.index = f.dlc >= 3 ? static_cast<std::uint16_t>(co::get_le(f, 1, 2)) : 0;
    reply.subindex = f.dlc >= 4 ? f.data[3] : 0;
    reply.value = co::sdo_abort::command_invalid;
  } else {
    reply.index = m.index;
    reply.subindex = m.subindex;
    std::uint32_t code = 0;
    switch (m.kind) {
      case co::SdoKind::upload_request: {
        std::uint32_t value = 0;
        std::uint8_t size = 0;
        code = sdo_upload(m.index, m.subindex, value, size);
        if (code == 0 && sdo_upload_string(m.index, m.subindex)) return;  // segmented: answered there
        reply.kind = co::SdoKind::upload_response;
        reply.value = value;
        reply.size = size;
        break;
      }
      case co::SdoKind::download_request:
        code = sdo_download(m.index, m.subindex, m.value, m.size);
        reply.kind = co::SdoKind::download_response;
        break;
      case co::SdoKind::abort:
        return;  // the client aborts: not answered
      default:
        code = co::sdo_abort::command_invalid;
        break;
    }
    if (code != 0) {
      reply.kind = co::SdoKind::abort;
      reply.value = code;
      reply.size = 0;
    }
  }
  sdo_send(co::encode_sdo(reply, channel_.node, /*from_server=*/true), reply.kind == co::SdoKind::abort);
}

void EmulatedDrive::sdo_send(const CanFrame& f, bool abort) {
  if (abort) {
    ++counters_.sdo_aborts;
    transfer_ = SdoTransfer{};  // an abort ends the transfer
  }
  transmit(f, counters_.tx_sdo);
}

// Abort transfer (CiA 301 7.2.4.3.17): 0x80, the multiplexer, the code (little endian).
void EmulatedDrive::sdo_abort(std::uint16_t index, std::uint8_t sub, std::uint32_t code) {
  CanFrame f;
  f.id = co::cob_id(co::Function::sdo_tx, channel_.node);
  f.dlc = 8;
  f.data = {static_cast<std::uint8_t>(kSdoAbort << 5), static_cast<std::uint8_t>(index & 0xFF),
            static_cast<std::uint8_t>(index >> 8), sub, static_cast<std::uint8_t>(code & 0xFF),
            static_cast<std::uint8_t>((code >> 8) & 0xFF), static_cast<std::uint8_t>((code >> 16) & 0xFF),
            static_cast<std::uint8_t>(code >> 24)};
  sdo_send(f, true);
}

// An upload of a string that does not fit an expedited answer (empty or over
// 4 bytes): initiate upload response 0x41 (scs 2, e = 0, s = 1), the
// multiplexer, the length in bytes 4..7; the segments follow on request.
bool EmulatedDrive::sdo_upload_string(std::uint16_t index, std::uint8_t sub) {
  const int s = find(index, sub);
  const int k = text_of(s);
  if (k < 0) return false;
  const std::uint32_t length = get(s);
  if (length >= 1 && length <= 4) return false;  // expedited
  transfer_ = SdoTransfer{};
  transfer_.kind = SdoTransfer::Kind::upload;
  transfer_.slot = s;
  transfer_.index = index;
  transfer_.subindex = sub;
  transfer_.size = length;
  transfer_.data = text_[static_cast<std::size_t>(k)];  // the value as it is now, for the whole transfer
  CanFrame f;
  f.id = co::cob_id(co::Function::sdo_tx, channel_.node);
  f.dlc = 8;
  f.data = {static_cast<std::uint8_t>(kSdoInitiateUpload << 5 | kSdoSizeIndicated), static_cast<std::uint8_t>(index & 0xFF),
            static_cast<std::uint8_t>(index >> 8), sub, static_cast<std::uint8_t>(length & 0xFF),
            static_cast<std::uint8_t>((length >> 8) & 0xFF), 0, 0};
  sdo_send(f, false);
  return true;
}

// Segmented transfers (CiA 301 7.2.4.3.5-.9), the server's side:
//  - initiate download, e = 0 (byte 0 001x nn0s): s = 1: the size in bytes
//    4..7; answered 0x60 + the multiplexer;
//  - download segment (000t nnnc): up to 7 bytes, 7 - n of them data, c = 1
//    on the last; answered 001t 0000 (scs 1, the same t); the value is
//    written (and checked as an expedited write would be) at the last;
//  - upload segment request (011t 0000): answered 000t nnnc with the next up
//    to 7 bytes, c = 1 on the last.
// t is 0 in the first segment and alternates; a segment whose t did not
// alternate is aborted with 0x05030000, a segment without an open transfer
// (or of the other direction) with 0x05040001.
void EmulatedDrive::sdo_segmented(const CanFrame& f) {
  const std::uint8_t cmd = f.data[0];
  const std::uint8_t cs = cmd >> 5;
  const bool t = (cmd & kSdoToggle) != 0;
  if (cs == kSdoInitiateDownload) {
    transfer_ = SdoTransfer{};  // a new initiate ends the open transfer
    const auto index = static_cast<std::uint16_t>(f.data[1] | f.data[2] << 8);
    const std::uint8_t sub = f.data[3];
    if ((cmd & 0x1C) != 0) return sdo_abort(index, sub, co::sdo_abort::command_invalid);  // x, n reserved with e = 0
    const int s = find(index, sub);
    if (s < 0) return sdo_abort(index, sub, index_exists(index) ? co::sdo_abort::no_subindex : co::sdo_abort::no_object);
    const ObjectEntry& e = od_[static_cast<std::size_t>(s)];
    if (e.access == Access::ro || e.access == Access::constant) return sdo_abort(index, sub, co::sdo_abort::read_only);
    const bool indicated = (cmd & kSdoSizeIndicated) != 0;
    const std::size_t size = static_cast<std::size_t>(f.data[4]) | static_cast<std::size_t>(f.data[5]) << 8 |
                             static_cast<std::size_t>(f.data[6]) << 16 | static_cast<std::size_t>(f.data[7]) << 24;
    const bool is_text = e.type == DataType::visible_string;
    if (indicated && is_text && size > kMaxTextBytes) return sdo_abort(index, sub, co::sdo_abort::length_too_high);
    if (indicated && !is_text && size != co::size_of(e.type)) return sdo_abort(index, sub, co::sdo_abort::length_mismatch);
    transfer_.kind = SdoTransfer::Kind::download;
    transfer_.slot = s;
    transfer_.index = index;
    transfer_.subindex = sub;
    transfer_.size_indicated = indicated;
    transfer_.size = size;
    CanFrame r;
    r.id = co::cob_id(co::Function::sdo_tx, channel_.node);
    r.dlc = 8;
    r.data = {0x60, f.data[1], f.data[2], sub, 0, 0, 0, 0};  // scs 3: initiate download response
    sdo_send(r, false);
    return;
  }
  const bool download = cs == kSdoDownloadSegment;
  const SdoTransfer::Kind wanted = download ? SdoTransfer::Kind::download : SdoTransfer::Kind::upload;
  if (transfer_.kind != wanted) {
    // No such transfer open: as any command the server cannot take, the abort
    // echoes the bytes where an initiate has its multiplexer.
    const std::uint16_t index = static_cast<std::uint16_t>(f.data[1] | f.data[2] << 8);
    const std::uint8_t sub = f.data[3];
    transfer_ = SdoTransfer{};
    return sdo_abort(index, sub, co::sdo_abort::command_invalid);
  }
  const std::uint16_t index = transfer_.index;
  const std::uint8_t sub = transfer_.subindex;
  if (!download && (cmd & 0x0F) != 0) return sdo_abort(index, sub, co::sdo_abort::command_invalid);  // reserved
  if (t != transfer_.toggle) return sdo_abort(index, sub, co::sdo_abort::toggle_bit);
  CanFrame r;
  r.id = co::cob_id(co::Function::sdo_tx, channel_.node);
  r.dlc = 8;
  if (!download) {
    const std::size_t left = transfer_.size - transfer_.offset;
    const std::size_t count = left < 7 ? left : 7;
    const bool last = transfer_.offset + count == transfer_.size;
    r.data[0] = static_cast<std::uint8_t>((t ? kSdoToggle : 0) | (7 - count) << 1 | (last ? kSdoLast : 0));
    for (std::size_t i = 0; i < count; ++i) r.data[1 + i] = transfer_.data[transfer_.offset + i];
    transfer_.offset += count;
    transfer_.toggle = !t;
    if (last) transfer_ = SdoTransfer{};
    sdo_send(r, false);
    return;
  }
  const std::size_t count = 7 - ((cmd >> 1) & 0x07);
  const bool last = (cmd & kSdoLast) != 0;
  const ObjectEntry& e = od_[static_cast<std::size_t>(transfer_.slot)];
  const bool is_text = e.type == DataType::visible_string;
  const std::size_t capacity = is_text ? kMaxTextBytes : co::size_of(e.type);
  if (transfer_.offset + count > capacity) return sdo_abort(index, sub, co::sdo_abort::length_too_high);
  for (std::size_t i = 0; i < count; ++i) transfer_.data[transfer_.offset + i] = f.data[1 + i];
  transfer_.offset += count;
  transfer_.toggle = !t;
  if (last) {
    const std::size_t n = transfer_.offset;
    if (transfer_.size_indicated && n != transfer_.size) return sdo_abort(index, sub, co::sdo_abort::length_mismatch);
    std::uint32_t code = 0;
    if (is_text) {
      code = write_text(transfer_.slot, transfer_.data.data(), n);
    } else {
      std::uint32_t v = 0;
      for (std::size_t i = n; i-- > 0;) v = v << 8 | transfer_.data[i];
      code = n == 0 ? co::sdo_abort::length_too_low : sdo_download(index, sub, v, static_cast<std::uint8_t>(n));
    }
    if (code != 0) return sdo_abort(index, sub, code);
    transfer_ = SdoTransfer{};
  }
  r.data[0] = static_cast<std::uint8_t>(0x20 | (t ? kSdoToggle : 0));  // scs 1: download segment response
  sdo_send(r, false);
}

std::uint32_t EmulatedDrive::sdo_upload(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                        std::uint8_t& size) const {
  const int s = find(index, sub);
  if (s < 0) return index_exists(index) ? co::sdo_abort::no_subindex : co::sdo_abort::no_object;
  const ObjectEntry& e = od_[static_cast<std::size_t>(s)];
  if (e.access == Access::wo) return co::sdo_abort::write_only;
  const int k = text_of(s);
  if (k >= 0) {  // a string of 1..4 bytes goes expedited (longer ones: sdo_upload_string)
    const std::uint32_t n = e.value < 4 ? e.value : 4;
    value = 0;
    for (std::uint32_t i = n; i-- > 0;) value = value << 8 | text_[static_cast<std::size_t>(k)][i];
    size = static_cast<std::uint8_t>(n);
    return 0;
  }
  value = e.value;
  size = co::size_of(e.type);
  return 0;
}

std::uint32_t EmulatedDrive::check_mapping_entry(bool rpdo, std::uint32_t entry) const {
  const int s = find(co::entry_index(entry), co::entry_subindex(entry));
  if (s < 0) return co::sdo_abort::not_mappable;
  const ObjectEntry& o = od_[static_cast<std::size_t>(s)];
  if (!o.pdo_mappable) return co::sdo_abort::not_mappable;
  // An RPDO writes its objects, a TPDO reads them.
  if (rpdo ? (o.access == Access::ro || o.access == Access::constant) : o.access == Access::wo)
    return co::sdo_abort::not_mappable;
  if (co::entry_bits(entry) != 8 * co::size_of(o.type)) return co::sdo_abort::not_mappable;
  return 0;
}

std::uint32_t EmulatedDrive::check_value(int slot, std::uint32_t v) const {
  const ObjectEntry& e = od_[static_cast<std::size_t>(slot)];
  const std::int32_t sv = is_signed(e.type) ? co::as_signed(v, 8 * co::size_of(e.type)) : static_cast<std::int32_t>(v);
  switch (e.index) {
    case co::od::consumer_heartbeat_time:  // node << 16 | ms; bits 24..31 reserved
      if ((v >> 24) != 0 || ((v >> 16) & 0xFF) > co::kMaxNodeId) return co::sdo_abort::value_range;
      break;
    case co::od::rpdo_communication:  // 0..240: synchronous (actuated at the next SYNC)
      if (e.subindex == 2 && v > 240) return co::sdo_abort::value_range;
      break;
    case co::od::tpdo_communication:
    case co::od::tpdo_communication + 1:  // 1..240: every n-th SYNC
      if (e.subindex == 2 && (v < 1 || v > 240)) return co::sdo_abort::value_range;
      break;
    case kFaultInjectionObject:
      if (v == 0) return co::sdo_abort::value_range;
      break;
    case co::od::abort_connection_option:
      if (sv < 0 || sv > 3) return co::sdo_abort::value_range;
      break;
    case co::od::quick_stop_option:
      if (sv < 0 || sv > 8) return co::sdo_abort::value_range;
      break;
    case co::od::modes_of_operation:  // no mode or cyclic synchronous torque
      if (sv != 0 && sv != co::kModeCyclicSynchronousTorque) return co::sdo_abort::value_range;
      break;
    case co::od::max_torque:  // at most the drive's own limit
      if (v > channel_.max_torque_per_mille) return co::sdo_abort::value_range;
      break;
    default:
      break;
  }
  return 0;
}

std::uint32_t EmulatedDrive::sdo_download(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                          std::uint8_t size) {
  const int s = find(index, sub);
  if (s < 0) return index_exists(index) ? co::sdo_abort::no_subindex : co::sdo_abort::no_object;
  const ObjectEntry& e = od_[static_cast<std::size_t>(s)];
  if (e.access == Access::ro || e.access == Access::constant) return co::sdo_abort::read_only;
  if (e.type == DataType::visible_string) {  // expedited: the string is the 1..4 bytes sent (all 4 if no size)
    std::uint8_t bytes[4];
    const std::uint8_t n = size == 0 ? 4 : size;
    for (std::uint8_t i = 0; i < n; ++i) bytes[i] = static_cast<std::uint8_t>(value >> (8 * i));
    return write_text(s, bytes, n);
  }
  if (size != 0 && size != co::size_of(e.type)) return co::sdo_abort::length_mismatch;
  const std::uint32_t v = value & type_mask(e.type);

  if (is_pdo_comm(index) && sub == 1) {
    // CiA 301 7.5.2.35: 11-bit identifiers only, none of the restricted ones
    // (7.3.5); the identifier of a valid PDO cannot change (disable it first: bit 31).
    if ((v & 0x3FFFF800u) != 0 || co::restricted_cob_id(v & 0x7FF)) return co::sdo_abort::value_range;
    const std::uint32_t cur = e.value;
    const bool cur_valid = (cur & co::kPdoCobIdInvalid) == 0, new_valid = (v & co::kPdoCobIdInvalid) == 0;
    if (cur_valid && new_valid && (cur & 0x7FF) != (v & 0x7FF)) return co::sdo_abort::value_range;
  }
  if (is_pdo_map(index)) {
    // CiA 301 7.5.2.36: the mapping changes only while its PDO is disabled,
    // the entries only while sub-index 0 is 0; sub-index 0 = n validates.
    const bool rpdo = index == co::od::rpdo_mapping;
    const std::uint16_t comm = static_cast<std::uint16_t>(index - co::od::rpdo_mapping + co::od::rpdo_communication);
    if ((get(find(comm, 1)) & co::kPdoCobIdInvalid) == 0) return co::sdo_abort::device_state;
    if (sub == 0) {
      if (v > 8) return co::sdo_abort::value_range;
      int bits = 0;
      for (std::uint32_t i = 1; i <= v; ++i) {
        const std::uint32_t entry = get(find(index, static_cast<std::uint8_t>(i)));
        const std::uint32_t code = check_mapping_entry(rpdo, entry);
        if (code != 0) return code;
        bits += co::entry_bits(entry);
        if (bits > 64) return co::sdo_abort::pdo_too_long;
      }
    } else {
      if (get(find(index, 0)) != 0) return co::sdo_abort::device_state;
      if (v != 0) {
        const std::uint32_t code = check_mapping_entry(rpdo, v);
        if (code != 0) return code;
      }
    }
  }
  const std::uint32_t code = check_value(s, v);
  if (code != 0) return code;

  if (s == s_mode_ && mode_refused_) return 0;  // fault injection: acknowledged, not taken
  set(s, v);
  if (index == kFaultInjectionObject) {
    ++counters_.faults_injected;
    raise_error(static_cast<std::uint16_t>(v), true);
  } else if (is_pdo_comm(index) || is_pdo_map(index)) {
    rebuild_pdos();
  } else if (s == s_producer_) {
    next_heartbeat_ = now_ + static_cast<TimeNs>(v) * hal::kNsPerMs;
  } else if (s == s_consumer_) {
    consumer_armed_ = false;  // re-armed by the next heartbeat of the (new) producer
  } else if (s == s_controlword_) {
    apply_controlword(static_cast<std::uint16_t>(v));  // an SDO write acts at once
    set(s_statusword_, statusword());
  }
  return 0;
}

// ---- CiA 402 state machine ---------------------------------------------

bool EmulatedDrive::live() const {
  return state_ == cia::State::operation_enabled || state_ == cia::State::quick_stop_active;
}

void EmulatedDrive::enter(cia::State s) {
  if (s == state_) return;
  const bool was_live = live();
  state_ = s;
  if (was_live && !live()) q_hold_ = q_;  // the brake engages where the joint is
  if (s == cia::State::quick_stop_active) {
    q_quick_stop_ = q_;
    quick_stop_holding_ = false;
    ++counters_.quick_stops;
  }
  if (s == cia::State::fault_reaction_active) {
    fault_reaction_since_ = now_;
    ++counters_.faults;
  }
  set(s_statusword_, statusword());
}

void EmulatedDrive::quick_stop_now() {
  enter(cia::State::quick_stop_active);  // 11
  if (get_signed(s_quick_stop_option_) == static_cast<int>(cia::QuickStopOption::disable_drive))
    enter(cia::State::switch_on_disabled);  // 12 at once: torque off, the brake holds
}

void EmulatedDrive::apply_controlword(std::uint16_t cw) {
  const std::uint16_t previous = applied_controlword_;
  applied_controlword_ = cw;
  if ((cw & cia::cw::fault_reset) != 0 && (previous & cia::cw::fault_reset) == 0) {
    clear_errors();
    if (state_ == cia::State::fault) {
      enter(cia::State::switch_on_disabled);  // 15
      return;
    }
  }
  const cia::Command c = cia::decode_controlword(cw, state_);
  cia::State next = cia::device_transition(state_, c);
  if (state_ == cia::State::quick_stop_active && next == cia::State::operation_enabled) {
    // 16: only for option codes 5..8, and only on a new enable command: a
    // drive that stopped on its own (0x6007) while the master kept sending
    // enable operation stays stopped.
    const auto option = static_cast<cia::QuickStopOption>(get_signed(s_quick_stop_option_));
    const bool was_enable = cia::decode_controlword(previous, cia::State::operation_enabled) == cia::Command::enable_operation;
    if (!cia::stays_in_quick_stop(option) || was_enable) next = state_;
  }
  if (next == cia::State::quick_stop_active && state_ != cia::State::quick_stop_active) {
    quick_stop_now();
  } else {
    enter(next);
  }
}

void EmulatedDrive::abort_connection_reaction() {
  switch (static_cast<cia::AbortConnectionOption>(get_signed(s_abort_option_))) {
    case cia::AbortConnectionOption::no_action: break;
    case cia::AbortConnectionOption::fault: enter(cia::State::fault_reaction_active); break;  // 13
    case cia::AbortConnectionOption::disable_voltage: enter(cia::State::switch_on_disabled); break;  // 9
    case cia::AbortConnectionOption::quick_stop: quick_stop_now(); break;  // 11
  }
}

void EmulatedDrive::raise_error(std::uint16_t code, bool fault) {
  set(s_error_register_, get(s_error_register_) | error_register_bits(code));
  send_emcy(code);
  if (fault && state_ != cia::State::fault) enter(cia::State::fault_reaction_active);  // 13
}

void EmulatedDrive::clear_errors() {
  if (get(s_error_register_) == 0) return;
  set(s_error_register_, 0);
  send_emcy(co::emcy_code::no_error);  // error reset
}

bool EmulatedDrive::may_emcy() const {
  return nmt_ == co::NmtState::pre_operational || nmt_ == co::NmtState::operational;
}

void EmulatedDrive::send_emcy(std::uint16_t code) {
  if (!may_emcy()) return;
  co::Emergency e;
  e.node = channel_.node;
  e.error_code = code;
  e.error_register = static_cast<std::uint8_t>(get(s_error_register_));
  transmit(co::encode_emcy(e), counters_.tx_emcy);
}

std::uint16_t EmulatedDrive::statusword() const {
  std::uint16_t s = cia::encode_statusword(state_);
  if (state_ == cia::State::operation_enabled && static_cast<std::int8_t>(get(s_mode_)) != co::kModeCyclicSynchronousTorque)
    s &= static_cast<std::uint16_t>(~cia::sw::follows_command);
  if (torque_limited_ && live()) s |= cia::sw::internal_limit;  // the torque of the last period was cut at a limit
  if (get(s_error_register_) != 0 && state_ != cia::State::fault && state_ != cia::State::fault_reaction_active)
    s |= cia::sw::warning;
  return s;
}

double EmulatedDrive::torque_limit() const { return get(s_max_torque_) * channel_.joint_torque_per_mille(); }

JointActuation EmulatedDrive::actuation() const {
  JointActuation a;
  if (state_ == cia::State::operation_enabled) {
    a.kind = Actuation::torque;
    if (static_cast<std::int8_t>(get(s_mode_)) == co::kModeCyclicSynchronousTorque) {
      const std::int32_t target = get_signed(s_target_torque_);
      const std::int32_t limit = static_cast<std::int32_t>(get(s_max_torque_));
      const std::int32_t cut = target > limit ? limit : (target < -limit ? -limit : target);
      a.limited = cut != target;
      a.torque = co::joint_torque(channel_, static_cast<std::int16_t>(cut));
    }
    return a;
  }
  if (state_ == cia::State::quick_stop_active) {
    a.kind = Actuation::velocity_loop;
    a.deceleration = quick_stop_holding_ ? 0.0 : parameters_.quick_stop_deceleration;
    a.hold_position = q_quick_stop_;
    a.torque_limit = torque_limit();
    return a;
  }
  a.kind = Actuation::brake;
  a.hold_position = q_hold_;
  a.torque_limit = parameters_.brake_holding_torque;
  return a;
}

void EmulatedDrive::complete_cycle(TimeNs now, double q, double qd, double motor_torque, bool torque_limited,
                                   bool brake_slipped) {
  now_ = now;
  q_ = q;
  qd_ = qd;
  torque_limited_ = torque_limited;
  if (brake_slipped && !live()) q_hold_ = q;  // a slipping brake grips again where the joint is
  apply_controlword(static_cast<std::uint16_t>(get(s_controlword_)));
  const auto option = static_cast<cia::QuickStopOption>(get_signed(s_quick_stop_option_));
  if (state_ == cia::State::quick_stop_active &&
      (std::abs(qd) < parameters_.standstill_velocity || option == cia::QuickStopOption::disable_drive)) {
    // Standstill: 12 (the brake engages), or hold here for 0x605A = 5..8.
    if (!cia::stays_in_quick_stop(option)) {
      enter(cia::State::switch_on_disabled);
    } else if (!quick_stop_holding_) {
      quick_stop_holding_ = true;
      q_quick_stop_ = q;
    }
  }
  if (state_ == cia::State::fault_reaction_active) enter(cia::State::fault);  // 14
  set(s_position_, static_cast<std::uint32_t>(co::position_counts(channel_, q)));
  set(s_velocity_, static_cast<std::uint32_t>(co::velocity_counts(channel_, qd)));
  set(s_torque_actual_, static_cast<std::uint16_t>(co::torque_per_mille(channel_, motor_torque)));
  set(s_mode_display_, get(s_mode_));
  set(s_statusword_, statusword());
  send_tpdos();
}

// ---- Timers -------------------------------------------------------------

void EmulatedDrive::poll(TimeNs now) {
  now_ = now;
  const std::uint32_t producer_ms = get(s_producer_);
  if (producer_ms > 0 && now >= next_heartbeat_) {
    transmit(co::encode_heartbeat({channel_.node, nmt_}), counters_.tx_heartbeat);
    const TimeNs period = static_cast<TimeNs>(producer_ms) * hal::kNsPerMs;
    next_heartbeat_ += period;
    if (next_heartbeat_ <= now) next_heartbeat_ = now + period;  // fell behind: no burst
  }
  const std::uint32_t consumer = get(s_consumer_);
  const TimeNs consumer_time = static_cast<TimeNs>(consumer & 0xFFFF) * hal::kNsPerMs;
  if (consumer_armed_ && consumer_time > 0 && now >= consumer_last_ + consumer_time) {
    consumer_armed_ = false;  // until the next heartbeat
    ++counters_.heartbeat_timeouts;
    const bool enabled = state_ == cia::State::operation_enabled;
    raise_error(co::emcy_code::heartbeat_error, false);
    if (enabled) abort_connection_reaction();
  }
  const TimeNs rpdo_time = static_cast<TimeNs>(get(s_rpdo_timer_)) * hal::kNsPerMs;
  if (rpdo_armed_ && rpdo_time > 0 && nmt_ == co::NmtState::operational && now >= rpdo_last_ + rpdo_time) {
    rpdo_armed_ = false;  // until the next RPDO
    ++counters_.rpdo_timeouts;
    const bool enabled = state_ == cia::State::operation_enabled;
    raise_error(co::emcy_code::rpdo_timeout, false);
    if (enabled) abort_connection_reaction();
  }
  if (state_ == cia::State::fault_reaction_active && now >= fault_reaction_since_ + kFaultReactionTime)
    enter(cia::State::fault);  // 14
}

TimeNs EmulatedDrive::next_deadline() const {
  TimeNs t = kNever;
  auto earliest = [&t](TimeNs c) { t = c < t ? c : t; };
  if (get(s_producer_) > 0) earliest(next_heartbeat_);
  const std::uint32_t consumer_ms = get(s_consumer_) & 0xFFFF;
  if (consumer_armed_ && consumer_ms > 0) earliest(consumer_last_ + static_cast<TimeNs>(consumer_ms) * hal::kNsPerMs);
  const std::uint32_t rpdo_ms = get(s_rpdo_timer_);
  if (rpdo_armed_ && rpdo_ms > 0 && nmt_ == co::NmtState::operational)
    earliest(rpdo_last_ + static_cast<TimeNs>(rpdo_ms) * hal::kNsPerMs);
  if (state_ == cia::State::fault_reaction_active) earliest(fault_reaction_since_ + kFaultReactionTime);
  return t;
}

// ---- Transmission -------------------------------------------------------

void EmulatedDrive::send_tpdos() {
  if (nmt_ != co::NmtState::operational) return;
  for (int k = 0; k < kTpdos; ++k) {
    const PdoRuntime& p = tpdo_[static_cast<std::size_t>(k)];
    if (!p.valid) continue;
    std::uint8_t& count = tpdo_sync_count_[static_cast<std::size_t>(k)];
    if (++count < p.transmission_type) continue;  // every n-th SYNC
    count = 0;
    std::array<std::uint32_t, 8> values{};
    for (int i = 0; i < p.mapping.count; ++i) values[static_cast<std::size_t>(i)] = get(p.slot[static_cast<std::size_t>(i)]);
    send_tpdo_frame(k, co::pack_pdo(p.mapping, p.cob_id, values.data()));
  }
  if (unknown_cob_id_) {
    CanFrame f;
    f.id = co::cob_id(co::Function::tpdo3, channel_.node);  // not configured on this drive
    f.dlc = 8;
    for (std::size_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
    transmit(f, counters_.tx_malformed);
  }
}

void EmulatedDrive::send_tpdo_frame(int k, CanFrame f) {
  const std::size_t kk = static_cast<std::size_t>(k);
  if (tpdo_delay_ > 0) {
    auto& ring = delayed_[kk];
    int& head = delayed_head_[kk];
    int& count = delayed_count_[kk];
    const CanFrame out = ring[static_cast<std::size_t>(head)];
    const bool full = count == tpdo_delay_;
    ring[static_cast<std::size_t>((head + count) % tpdo_delay_)] = f;
    if (!full) {
      ++count;
      return;
    }
    head = (head + 1) % tpdo_delay_;
    f = out;
  }
  if (drop_fraction_ > 0.0) {
    const double u = static_cast<double>(next_random() >> 8) * (1.0 / 16777216.0);
    if (u < drop_fraction_) {
      ++counters_.tx_dropped;
      return;
    }
  }
  if (tpdo_wrong_dlc_) {
    f.dlc = static_cast<std::uint8_t>(f.dlc > 0 ? f.dlc - 1 : 1);
    transmit(f, counters_.tx_malformed);
    return;
  }
  transmit(f, counters_.tx_tpdo);
}

bool EmulatedDrive::transmit(const CanFrame& f, std::uint64_t& counter) {
  if (silent_ || bus_off_) {
    ++counters_.tx_suppressed;
    return false;
  }
  if (bus_->send(f, now_ + kTxTimeout) != hal::CanResult::ok) {
    ++counters_.tx_failed;
    return false;
  }
  ++counter;
  return true;
}

// ---- Fault injection ----------------------------------------------------

void EmulatedDrive::inject_fault(std::uint16_t error_code, TimeNs now) {
  now_ = now;
  ++counters_.faults_injected;
  raise_error(error_code, true);
}

void EmulatedDrive::set_bus_off(bool on, TimeNs now) {
  if (on == bus_off_) return;
  now_ = now;
  bus_off_ = on;
  if (!on) send_emcy(kEmcyRecoveredFromBusOff);
}

void EmulatedDrive::set_tpdo_drop(double fraction, std::uint32_t seed) {
  drop_fraction_ = fraction < 0.0 ? 0.0 : (fraction > 1.0 ? 1.0 : fraction);
  rng_ = seed != 0 ? seed : 0x9E3779B9u;
}

void EmulatedDrive::set_tpdo_delay(int cycles) {
  tpdo_delay_ = cycles < 0 ? 0 : (cycles > kMaxTpdoDelay ? kMaxTpdoDelay : cycles);
  for (int k = 0; k < kTpdos; ++k) {
    delayed_count_[static_cast<std::size_t>(k)] = 0;
    delayed_head_[static_cast<std::size_t>(k)] = 0;
  }
}

std::uint32_t EmulatedDrive::next_random() {  // xorshift32 (Marsaglia 2003)
  rng_ ^= rng_ << 13;
  rng_ ^= rng_ >> 17;
  rng_ ^= rng_ << 5;
  return rng_;
}

}  // namespace osftde::sim
