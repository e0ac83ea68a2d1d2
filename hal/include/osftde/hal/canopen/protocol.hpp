// CANopen (CiA 301) services used by the firmware and the drive emulator: the
// predefined connection set's COB-IDs, NMT, SYNC, heartbeat, EMCY and the
// expedited and segmented SDO frames. Each codec is a pure function from fields to a CanFrame and
// back; a decoder returns false for a frame that is not what it decodes (wrong
// COB-ID, wrong DLC, reserved command), never reads past `dlc`, never throws.
#pragma once

#include <cstdint>

#include "osftde/hal/can/can_iface.hpp"

namespace osftde::hal::canopen {

// ---- The predefined connection set (CiA 301, 7.3.5) ----------------------
enum class Function : std::uint16_t {
  nmt = 0x000,
  sync = 0x080,  // SYNC is 0x080 itself; EMCY is 0x080 + node
  emcy = 0x080,
  tpdo1 = 0x180, rpdo1 = 0x200, tpdo2 = 0x280, rpdo2 = 0x300,
  tpdo3 = 0x380, rpdo3 = 0x400, tpdo4 = 0x480, rpdo4 = 0x500,
  sdo_tx = 0x580,  // server -> client (the drive answers)
  sdo_rx = 0x600,  // client -> server (the firmware asks)
  heartbeat = 0x700,
};
constexpr std::uint8_t kMaxNodeId = 127;
constexpr bool valid_node_id(int node) { return node >= 1 && node <= kMaxNodeId; }
constexpr std::uint32_t cob_id(Function f, std::uint8_t node) { return static_cast<std::uint32_t>(f) + node; }
// The node of a node-addressed COB-ID, 0 if `id` is not `f` for any node.
constexpr std::uint8_t node_of(Function f, std::uint32_t id) {
  const std::uint32_t base = static_cast<std::uint32_t>(f);
  return (id > base && id <= base + kMaxNodeId) ? static_cast<std::uint8_t>(id - base) : 0;
}

// CiA 301 (v4.2, 7.3.5, table "restricted CAN-IDs"): identifiers no
// configurable object (PDO, SYNC, EMCY, TIME) may take, because NMT, the
// default SDO channels, NMT error control and LSS use them or are reserved.
constexpr bool restricted_cob_id(std::uint32_t id) {
  return id <= 0x07F || (id >= 0x101 && id <= 0x180) || (id >= 0x581 && id <= 0x5FF) ||
         (id >= 0x601 && id <= 0x67F) || (id >= 0x6E0 && id <= 0x6FF) || (id >= 0x701 && id <= 0x7FF);
}

// ---- NMT (CiA 301, 7.2.8.3.1) -------------------------------------------
enum class NmtCommand : std::uint8_t {
  start = 0x01, stop = 0x02, enter_pre_operational = 0x80, reset_node = 0x81, reset_communication = 0x82,
};
// The NMT state a node reports in its heartbeat.
enum class NmtState : std::uint8_t { boot_up = 0x00, stopped = 0x04, operational = 0x05, pre_operational = 0x7F };
const char* to_string(NmtState s);
const char* to_string(NmtCommand c);

struct NmtFrame {
  NmtCommand command = NmtCommand::start;
  std::uint8_t node = 0;  // 0 = every node
};
CanFrame encode_nmt(const NmtFrame& m);
bool decode_nmt(const CanFrame& f, NmtFrame& out);

// ---- SYNC (CiA 301, 7.2.5) -----------------------------------------------
// Without counter (DLC 0), or with a counter 1..240 (DLC 1) when 0x1019 > 1.
CanFrame encode_sync(std::uint8_t counter = 0);
bool decode_sync(const CanFrame& f, std::uint8_t& counter);

// ---- Heartbeat (CiA 301, 7.2.8.3.2.2) -----------------------------------
struct Heartbeat {
  std::uint8_t node = 0;
  NmtState state = NmtState::boot_up;
};
CanFrame encode_heartbeat(const Heartbeat& h);
bool decode_heartbeat(const CanFrame& f, Heartbeat& out);

// ---- EMCY (CiA 301, 7.2.7) -----------------------------------------------
struct Emergency {
  std::uint8_t node = 0;
  std::uint16_t error_code = 0;      // 0x0000 = error reset / no error; CiA 402 codes below
  std::uint8_t error_register = 0;   // 0x1001
  std::uint8_t manufacturer[5] = {};
};
CanFrame encode_emcy(const Emergency& e);
bool decode_emcy(const CanFrame& f, Emergency& out);
// A few error codes of CiA 301 table 21 and CiA 402 (enough to name what the emulator raises).
namespace emcy_code {
constexpr std::uint16_t no_error = 0x0000;
constexpr std::uint16_t generic = 0x1000;
constexpr std::uint16_t overcurrent = 0x2310;        // continuous over-current
constexpr std::uint16_t dc_link_overvoltage = 0x3210;
constexpr std::uint16_t motor_overtemperature = 0x4310;
constexpr std::uint16_t heartbeat_error = 0x8130;    // life guard / heartbeat error
constexpr std::uint16_t pdo_length = 0x8210;         // PDO not processed due to length error
constexpr std::uint16_t rpdo_timeout = 0x8250;
constexpr std::uint16_t following_error = 0x8611;
}  // namespace emcy_code
const char* emcy_code_name(std::uint16_t code);

// ---- Expedited SDO (CiA 301, 7.2.4.3) ------------------------------------
// The initiate frames of a transfer with the data in the frame (at most 4
// bytes), the download's confirmation, the upload request and the abort.
// Segmented transfers (the initiate without e, the segments) are below; block
// transfers are not implemented.
enum class SdoKind : std::uint8_t {
  download_request,   // client writes index:sub = value (size bytes)
  download_response,  // server confirms
  upload_request,     // client reads index:sub
  upload_response,    // server returns value (size bytes)
  abort,              // either side; value = abort code
};
struct SdoMessage {
  SdoKind kind = SdoKind::upload_request;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;  // data (little endian on the wire) or the abort code
  std::uint8_t size = 0;    // data bytes 1..4 in download_request/upload_response; 0 = not indicated
};
// Requests go on the client's COB-ID (0x600 + node), responses on the
// server's (0x580 + node); an abort on the sender's: `from_server` says which.
CanFrame encode_sdo(const SdoMessage& m, std::uint8_t node, bool from_server = false);
// Decodes an SDO frame the client receives (`from_server` true: 0x580 + node)
// or the server receives (false: 0x600 + node). Returns false on a command it
// does not know, a DLC other than 8, or a segmented/block command; `node` is
// set from the COB-ID.
bool decode_sdo(const CanFrame& f, bool from_server, SdoMessage& out, std::uint8_t& node);

// ---- Segmented SDO (CiA 301, 7.2.4.3.5-.9) -------------------------------
// An object longer than 4 bytes goes in segments of up to 7 bytes after an
// initiate that has e = 0 (and s = 1: the size in bytes 4..7). The command
// byte (byte 0): bits 7..5 the command specifier; in an initiate bit 1 e = 0
// and bit 0 s; in a segment bit 4 the toggle bit t (0 in the first segment,
// alternating, the same in a request and its response), bits 3..1 n (bytes
// of the segment that carry no data) and bit 0 c (no more segments). Segments
// carry no index and sub-index: they belong to the transfer open on the
// channel. The initiate download response is SdoKind::download_response.
enum class SdoSegmentedKind : std::uint8_t {
  download_initiate,          // client, ccs 1, e = 0: `size` bytes follow (if size_indicated)
  upload_initiate_response,   // server, scs 2, e = 0: `size` bytes follow (if size_indicated)
  download_segment,           // client, ccs 0: t, n, c and the data
  download_segment_response,  // server, scs 1: t
  upload_segment_request,     // client, ccs 3: t
  upload_segment,             // server, scs 0: t, n, c and the data
};
struct SdoSegmented {
  SdoSegmentedKind kind = SdoSegmentedKind::upload_segment_request;
  std::uint16_t index = 0;       // initiate frames only
  std::uint8_t subindex = 0;     // initiate frames only
  bool size_indicated = false;   // initiate frames: s
  std::uint32_t size = 0;        // initiate frames with s = 1: bytes of the object
  bool toggle = false;           // segment frames: t
  bool last = false;             // download_segment / upload_segment: c
  std::uint8_t count = 0;        // download_segment / upload_segment: data bytes, 0..7 (n = 7 - count)
  std::uint8_t data[7] = {};     // the first `count` are data
};
// On 0x600 + node for the client's kinds, 0x580 + node for the server's. Bytes
// that are not data or a field are 0.
CanFrame encode_sdo_segmented(const SdoSegmented& m, std::uint8_t node);
// Decodes a segmented-transfer frame the client (`from_server` true) or the
// server receives; false for any other frame (an expedited or abort frame:
// decode_sdo), a reserved bit set, a DLC other than 8, RTR.
bool decode_sdo_segmented(const CanFrame& f, bool from_server, SdoSegmented& out, std::uint8_t& node);

namespace sdo_abort {  // CiA 301 table 22
constexpr std::uint32_t toggle_bit = 0x05030000;
constexpr std::uint32_t timeout = 0x05040000;
constexpr std::uint32_t command_invalid = 0x05040001;
constexpr std::uint32_t out_of_memory = 0x05040005;
constexpr std::uint32_t unsupported_access = 0x06010000;
constexpr std::uint32_t write_only = 0x06010001;
constexpr std::uint32_t read_only = 0x06010002;
constexpr std::uint32_t no_object = 0x06020000;
constexpr std::uint32_t not_mappable = 0x06040041;
constexpr std::uint32_t pdo_too_long = 0x06040042;
constexpr std::uint32_t length_mismatch = 0x06070010;
constexpr std::uint32_t length_too_high = 0x06070012;
constexpr std::uint32_t length_too_low = 0x06070013;
constexpr std::uint32_t no_subindex = 0x06090011;
constexpr std::uint32_t value_range = 0x06090030;
constexpr std::uint32_t value_too_high = 0x06090031;
constexpr std::uint32_t value_too_low = 0x06090032;
constexpr std::uint32_t general = 0x08000000;
constexpr std::uint32_t device_state = 0x08000022;
}  // namespace sdo_abort
const char* sdo_abort_text(std::uint32_t code);

// Little-endian field access on a frame's data (CANopen is little endian).
inline std::uint32_t get_le(const CanFrame& f, int offset, int bytes) {
  std::uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | f.data[static_cast<std::size_t>(offset + i)];
  return v;
}
inline void put_le(CanFrame& f, int offset, int bytes, std::uint32_t v) {
  for (int i = 0; i < bytes; ++i) f.data[static_cast<std::size_t>(offset + i)] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace osftde::hal::canopen
