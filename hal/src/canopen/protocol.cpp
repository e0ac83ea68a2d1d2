#include "osftde/hal/canopen/protocol.hpp"

namespace osftde::hal::canopen {

const char* to_string(NmtState s) {
  switch (s) {
    case NmtState::boot_up: return "boot_up";
    case NmtState::stopped: return "stopped";
    case NmtState::operational: return "operational";
    case NmtState::pre_operational: return "pre_operational";
  }
  return "?";
}

const char* to_string(NmtCommand c) {
  switch (c) {
    case NmtCommand::start: return "start";
    case NmtCommand::stop: return "stop";
    case NmtCommand::enter_pre_operational: return "enter_pre_operational";
    case NmtCommand::reset_node: return "reset_node";
    case NmtCommand::reset_communication: return "reset_communication";
  }
  return "?";
}

CanFrame encode_nmt(const NmtFrame& m) {
  CanFrame f;
  f.id = static_cast<std::uint32_t>(Function::nmt);
  f.dlc = 2;
  f.data[0] = static_cast<std::uint8_t>(m.command);
  f.data[1] = m.node;
  return f;
}

bool decode_nmt(const CanFrame& f, NmtFrame& out) {
  if (f.id != static_cast<std::uint32_t>(Function::nmt) || f.dlc != 2 || f.rtr) return false;
  switch (f.data[0]) {
    case 0x01: case 0x02: case 0x80: case 0x81: case 0x82: break;
    default: return false;
  }
  if (f.data[1] > kMaxNodeId) return false;
  out.command = static_cast<NmtCommand>(f.data[0]);
  out.node = f.data[1];
  return true;
}

CanFrame encode_sync(std::uint8_t counter) {
  CanFrame f;
  f.id = static_cast<std::uint32_t>(Function::sync);
  f.dlc = counter ? 1 : 0;
  f.data[0] = counter;
  return f;
}

bool decode_sync(const CanFrame& f, std::uint8_t& counter) {
  if (f.id != static_cast<std::uint32_t>(Function::sync) || f.rtr || f.dlc > 1) return false;
  if (f.dlc == 1 && (f.data[0] < 1 || f.data[0] > 240)) return false;
  counter = f.dlc == 1 ? f.data[0] : 0;
  return true;
}

CanFrame encode_heartbeat(const Heartbeat& h) {
  CanFrame f;
  f.id = cob_id(Function::heartbeat, h.node);
  f.dlc = 1;
  f.data[0] = static_cast<std::uint8_t>(h.state);
  return f;
}

bool decode_heartbeat(const CanFrame& f, Heartbeat& out) {
  const std::uint8_t node = node_of(Function::heartbeat, f.id);
  if (node == 0 || f.dlc != 1 || f.rtr) return false;
  const std::uint8_t s = f.data[0] & 0x7F;  // bit 7: toggle of node guarding, not used by heartbeat
  switch (s) {
    case 0x00: case 0x04: case 0x05: case 0x7F: break;
    default: return false;
  }
  out.node = node;
  out.state = static_cast<NmtState>(s);
  return true;
}

CanFrame encode_emcy(const Emergency& e) {
  CanFrame f;
  f.id = cob_id(Function::emcy, e.node);
  f.dlc = 8;
  put_le(f, 0, 2, e.error_code);
  f.data[2] = e.error_register;
  for (int i = 0; i < 5; ++i) f.data[static_cast<std::size_t>(3 + i)] = e.manufacturer[i];
  return f;
}

bool decode_emcy(const CanFrame& f, Emergency& out) {
  const std::uint8_t node = node_of(Function::emcy, f.id);
  if (node == 0 || f.dlc != 8 || f.rtr) return false;
  out.node = node;
  out.error_code = static_cast<std::uint16_t>(get_le(f, 0, 2));
  out.error_register = f.data[2];
  for (int i = 0; i < 5; ++i) out.manufacturer[i] = f.data[static_cast<std::size_t>(3 + i)];
  return true;
}

const char* emcy_code_name(std::uint16_t code) {
  switch (code) {
    case emcy_code::no_error: return "error reset / no error";
    case emcy_code::generic: return "generic error";
    case emcy_code::overcurrent: return "continuous over-current";
    case emcy_code::dc_link_overvoltage: return "DC link over-voltage";
    case emcy_code::motor_overtemperature: return "motor over-temperature";
    case emcy_code::heartbeat_error: return "heartbeat error";
    case emcy_code::pdo_length: return "PDO not processed (length error)";
    case emcy_code::rpdo_timeout: return "RPDO timeout";
    case emcy_code::following_error: return "following error";
  }
  return "unknown error code";
}

// SDO command byte (CiA 301 7.2.4.3.3-.17): bits 7..5 the command specifier,
// for expedited transfers bit 1 e = 1, bit 0 s (size indicated), bits 3..2 n
// (bytes that do not contain data).
namespace {
constexpr std::uint8_t kCcsDownload = 1, kCcsUpload = 2, kScsUpload = 2, kScsDownload = 3, kAbort = 4;

std::uint8_t expedited_command(std::uint8_t cs, std::uint8_t size) {
  if (size == 0) return static_cast<std::uint8_t>((cs << 5) | 0x02);  // e = 1, s = 0: size not indicated
  return static_cast<std::uint8_t>((cs << 5) | ((4 - size) << 2) | 0x03);
}
std::uint32_t mask_bytes(std::uint32_t v, std::uint8_t size) {
  return size >= 4 || size == 0 ? v : v & ((1u << (8 * size)) - 1u);
}
}  // namespace

CanFrame encode_sdo(const SdoMessage& m, std::uint8_t node, bool from_server) {
  CanFrame f;
  from_server = from_server || m.kind == SdoKind::download_response || m.kind == SdoKind::upload_response;
  f.id = cob_id(from_server ? Function::sdo_tx : Function::sdo_rx, node);
  f.dlc = 8;
  const std::uint8_t size = m.size > 4 ? 4 : m.size;
  switch (m.kind) {
    case SdoKind::download_request: f.data[0] = expedited_command(kCcsDownload, size); break;
    case SdoKind::download_response: f.data[0] = kScsDownload << 5; break;
    case SdoKind::upload_request: f.data[0] = kCcsUpload << 5; break;
    case SdoKind::upload_response: f.data[0] = expedited_command(kScsUpload, size); break;
    case SdoKind::abort: f.data[0] = kAbort << 5; break;
  }
  put_le(f, 1, 2, m.index);
  f.data[3] = m.subindex;
  if (m.kind == SdoKind::download_request || m.kind == SdoKind::upload_response) {
    put_le(f, 4, 4, mask_bytes(m.value, size));
  } else if (m.kind == SdoKind::abort) {
    put_le(f, 4, 4, m.value);
  }
  return f;
}

bool decode_sdo(const CanFrame& f, bool from_server, SdoMessage& out, std::uint8_t& node) {
  node = node_of(from_server ? Function::sdo_tx : Function::sdo_rx, f.id);
  if (node == 0 || f.dlc != 8 || f.rtr) return false;
  const std::uint8_t cmd = f.data[0];
  const std::uint8_t cs = cmd >> 5;
  SdoMessage m;
  m.index = static_cast<std::uint16_t>(get_le(f, 1, 2));
  m.subindex = f.data[3];
  const bool expedited = (cmd & 0x02) != 0, size_indicated = (cmd & 0x01) != 0;
  const std::uint8_t size = size_indicated ? static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03)) : 0;
  if (cs == kAbort) {
    if ((cmd & 0x1F) != 0) return false;  // reserved bits set
    m.kind = SdoKind::abort;
    m.value = get_le(f, 4, 4);
  } else if (!from_server && cs == kCcsDownload) {
    if (!expedited || (cmd & 0x10) != 0) return false;  // segmented download: not supported; bit 4 reserved
    m.kind = SdoKind::download_request;
    m.size = size;
    m.value = mask_bytes(get_le(f, 4, 4), size);
  } else if (!from_server && cs == kCcsUpload) {
    if ((cmd & 0x1F) != 0) return false;  // reserved bits set
    m.kind = SdoKind::upload_request;
  } else if (from_server && cs == kScsDownload) {
    if ((cmd & 0x1F) != 0) return false;
    m.kind = SdoKind::download_response;
  } else if (from_server && cs == kScsUpload) {
    if (!expedited) return false;  // segmented upload: not supported
    m.kind = SdoKind::upload_response;
    m.size = size;
    m.value = mask_bytes(get_le(f, 4, 4), size);
  } else {
    return false;
  }
  out = m;
  return true;
}

// Segmented transfers (CiA 301 7.2.4.3.5-.9): ccs 1 / scs 2 with e = 0 (bit 4
// x and bits 3..2 n reserved: 0), ccs 0 / scs 0 segments (t, n, c), ccs 3 /
// scs 1 segment requests and confirmations (bits 3..0 reserved: 0).
namespace {
constexpr std::uint8_t kCcsDownloadSegment = 0, kCcsUploadSegment = 3, kScsUploadSegment = 0, kScsDownloadSegment = 1;
constexpr std::uint8_t kToggle = 0x10, kLast = 0x01;
}  // namespace

CanFrame encode_sdo_segmented(const SdoSegmented& m, std::uint8_t node) {
  CanFrame f;
  const bool from_server = m.kind == SdoSegmentedKind::upload_initiate_response ||
                           m.kind == SdoSegmentedKind::download_segment_response ||
                           m.kind == SdoSegmentedKind::upload_segment;
  f.id = cob_id(from_server ? Function::sdo_tx : Function::sdo_rx, node);
  f.dlc = 8;
  const std::uint8_t t = m.toggle ? kToggle : 0;
  const std::uint8_t count = m.count > 7 ? 7 : m.count;
  switch (m.kind) {
    case SdoSegmentedKind::download_initiate:
    case SdoSegmentedKind::upload_initiate_response:
      f.data[0] = static_cast<std::uint8_t>(
          ((m.kind == SdoSegmentedKind::download_initiate ? kCcsDownload : kScsUpload) << 5) | (m.size_indicated ? 1 : 0));
      put_le(f, 1, 2, m.index);
      f.data[3] = m.subindex;
      if (m.size_indicated) put_le(f, 4, 4, m.size);
      break;
    case SdoSegmentedKind::download_segment:
    case SdoSegmentedKind::upload_segment:
      f.data[0] = static_cast<std::uint8_t>(
          ((m.kind == SdoSegmentedKind::download_segment ? kCcsDownloadSegment : kScsUploadSegment) << 5) | t |
          ((7 - count) << 1) | (m.last ? kLast : 0));
      for (int i = 0; i < count; ++i) f.data[static_cast<std::size_t>(1 + i)] = m.data[i];
      break;
    case SdoSegmentedKind::download_segment_response:
      f.data[0] = static_cast<std::uint8_t>((kScsDownloadSegment << 5) | t);
      break;
    case SdoSegmentedKind::upload_segment_request:
      f.data[0] = static_cast<std::uint8_t>((kCcsUploadSegment << 5) | t);
      break;
  }
  return f;
}

bool decode_sdo_segmented(const CanFrame& f, bool from_server, SdoSegmented& out, std::uint8_t& node) {
  node = node_of(from_server ? Function::sdo_tx : Function::sdo_rx, f.id);
  if (node == 0 || f.dlc != 8 || f.rtr) return false;
  const std::uint8_t cmd = f.data[0];
  const std::uint8_t cs = cmd >> 5;
  SdoSegmented m;
  m.toggle = (cmd & kToggle) != 0;
  if ((!from_server && cs == kCcsDownload) || (from_server && cs == kScsUpload)) {
    if ((cmd & 0x1E) != 0) return false;  // e = 1 (expedited: decode_sdo), or x / n set
    m.kind = from_server ? SdoSegmentedKind::upload_initiate_response : SdoSegmentedKind::download_initiate;
    m.toggle = false;
    m.index = static_cast<std::uint16_t>(get_le(f, 1, 2));
    m.subindex = f.data[3];
    m.size_indicated = (cmd & 0x01) != 0;
    m.size = m.size_indicated ? get_le(f, 4, 4) : 0;
  } else if ((!from_server && cs == kCcsDownloadSegment) || (from_server && cs == kScsUploadSegment)) {
    m.kind = from_server ? SdoSegmentedKind::upload_segment : SdoSegmentedKind::download_segment;
    m.count = static_cast<std::uint8_t>(7 - ((cmd >> 1) & 0x07));
    m.last = (cmd & kLast) != 0;
    for (int i = 0; i < m.count; ++i) m.data[i] = f.data[static_cast<std::size_t>(1 + i)];
  } else if ((!from_server && cs == kCcsUploadSegment) || (from_server && cs == kScsDownloadSegment)) {
    if ((cmd & 0x0F) != 0) return false;  // reserved
    m.kind = from_server ? SdoSegmentedKind::download_segment_response : SdoSegmentedKind::upload_segment_request;
  } else {
    return false;
  }
  out = m;
  return true;
}

const char* sdo_abort_text(std::uint32_t code) {
  switch (code) {
    case sdo_abort::toggle_bit: return "toggle bit not alternated";
    case sdo_abort::timeout: return "SDO protocol timed out";
    case sdo_abort::command_invalid: return "client/server command specifier not valid or unknown";
    case sdo_abort::out_of_memory: return "out of memory";
    case sdo_abort::unsupported_access: return "unsupported access to an object";
    case sdo_abort::write_only: return "attempt to read a write only object";
    case sdo_abort::read_only: return "attempt to write a read only object";
    case sdo_abort::no_object: return "object does not exist in the object dictionary";
    case sdo_abort::not_mappable: return "object cannot be mapped to the PDO";
    case sdo_abort::pdo_too_long: return "number and length of mapped objects exceed PDO length";
    case sdo_abort::length_mismatch: return "data type does not match, length of service parameter does not match";
    case sdo_abort::length_too_high: return "data type does not match, length of service parameter too high";
    case sdo_abort::length_too_low: return "data type does not match, length of service parameter too low";
    case sdo_abort::no_subindex: return "sub-index does not exist";
    case sdo_abort::value_range: return "invalid value for parameter";
    case sdo_abort::value_too_high: return "value of parameter written too high";
    case sdo_abort::value_too_low: return "value of parameter written too low";
    case sdo_abort::general: return "general error";
    case sdo_abort::device_state: return "data cannot be transferred because of the present device state";
  }
  return "unknown abort code";
}

}  // namespace osftde::hal::canopen
