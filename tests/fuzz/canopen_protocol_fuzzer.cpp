// libFuzzer target: the CiA 301 codecs of hal/canopen/protocol.hpp on
// arbitrary frames (the record layout of fuzz_frames.hpp).
//
// Every record is given to every decoder (NMT, SYNC, heartbeat, EMCY, SDO
// expedited / abort and SDO segmented, each in both directions). Checked per
// decoder:
//  - the result does not depend on the bytes past dlc (the frame again with
//    those bytes changed decodes identically), and dlc > 8 or RTR is refused;
//  - a decoded value is a valid enum / in range (NMT command and state, SDO
//    kind, size 0..4, a value within its size, node 1..127);
//  - decode then encode gives the same frame: every byte the decoder reads
//    (NMT, SYNC, EMCY: all of them; heartbeat: all but the node-guarding
//    toggle bit 7; SDO: the command specifier, e/s/n where they apply, the
//    multiplexer and the data bytes of the transfer; segmented SDO: the
//    command byte, the multiplexer and size of an initiate, a segment's
//    7 - n data bytes) is reproduced, and the encoder writes 0 into the rest;
//    the encoded frame decodes to the same message;
//  - the COB-ID ranges are disjoint: at most one decoder accepts a frame.
// And the other way: a message built from the record's bytes (valid fields
// only) encodes to a frame that decodes back to it. `ctl` picks the SDO kind
// for that direction (ctl % 5) and, bit 3, an abort's sender (server); the
// segmented kind is ctl % 6.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_frames.hpp"
#include "osftde/hal/canopen/protocol.hpp"

namespace {

using namespace osftde;
using namespace osftde::hal::canopen;
using osftde::hal::CanFrame;

bool valid_command(NmtCommand c) {
  switch (c) {
    case NmtCommand::start: case NmtCommand::stop: case NmtCommand::enter_pre_operational:
    case NmtCommand::reset_node: case NmtCommand::reset_communication: return true;
  }
  return false;
}
bool valid_state(NmtState s) {
  switch (s) {
    case NmtState::boot_up: case NmtState::stopped: case NmtState::operational: case NmtState::pre_operational:
      return true;
  }
  return false;
}
bool same(const SdoMessage& a, const SdoMessage& b) {
  return a.kind == b.kind && a.index == b.index && a.subindex == b.subindex && a.value == b.value && a.size == b.size;
}
bool same(const Emergency& a, const Emergency& b) {
  return a.node == b.node && a.error_code == b.error_code && a.error_register == b.error_register &&
         std::memcmp(a.manufacturer, b.manufacturer, sizeof a.manufacturer) == 0;
}
std::uint32_t size_mask(std::uint8_t size) { return size == 0 || size >= 4 ? 0xFFFFFFFFu : (1u << (8 * size)) - 1u; }

// A decoder's accepted frame: classic, data frame, id in range.
void check_accepted(const CanFrame& f) {
  FUZZ_CHECK(f.id <= 0x7FF);
  FUZZ_CHECK(f.dlc <= 8);
  FUZZ_CHECK(!f.rtr);
}

int decode_nmt_checked(const CanFrame& f) {
  NmtFrame m, m2;
  const bool ok = decode_nmt(f, m);
  FUZZ_CHECK(decode_nmt(fuzz::with_garbage_past_dlc(f), m2) == ok);
  if (!ok) return 0;
  check_accepted(f);
  FUZZ_CHECK(m2.command == m.command && m2.node == m.node);
  FUZZ_CHECK(f.id == 0 && f.dlc == 2);
  FUZZ_CHECK(valid_command(m.command));
  FUZZ_CHECK(m.node <= kMaxNodeId);  // 0 = every node
  FUZZ_CHECK(to_string(m.command)[0] != '?');
  const CanFrame e = encode_nmt(m);
  FUZZ_CHECK(fuzz::same_frame(e, f));
  NmtFrame m3;
  FUZZ_CHECK(decode_nmt(e, m3) && m3.command == m.command && m3.node == m.node);
  return 1;
}

int decode_sync_checked(const CanFrame& f) {
  std::uint8_t c = 0xEE, c2 = 0xEE;
  const bool ok = decode_sync(f, c);
  FUZZ_CHECK(decode_sync(fuzz::with_garbage_past_dlc(f), c2) == ok);
  if (!ok) return 0;
  check_accepted(f);
  FUZZ_CHECK(c2 == c);
  FUZZ_CHECK(f.id == 0x080 && f.dlc <= 1);
  FUZZ_CHECK(c <= 240);
  FUZZ_CHECK((c == 0) == (f.dlc == 0));
  const CanFrame e = encode_sync(c);
  FUZZ_CHECK(fuzz::same_frame(e, f));
  return 1;
}

int decode_heartbeat_checked(const CanFrame& f) {
  Heartbeat h, h2;
  const bool ok = decode_heartbeat(f, h);
  FUZZ_CHECK(decode_heartbeat(fuzz::with_garbage_past_dlc(f), h2) == ok);
  if (!ok) return 0;
  check_accepted(f);
  FUZZ_CHECK(h2.node == h.node && h2.state == h.state);
  FUZZ_CHECK(valid_node_id(h.node) && f.id == 0x700u + h.node && f.dlc == 1);
  FUZZ_CHECK(valid_state(h.state));
  FUZZ_CHECK(to_string(h.state)[0] != '?');
  CanFrame e = encode_heartbeat(h);
  FUZZ_CHECK(e.data[0] == (f.data[0] & 0x7F));  // bit 7: node guarding's toggle, not part of a heartbeat
  e.data[0] = f.data[0];
  FUZZ_CHECK(fuzz::same_frame(e, f));
  return 1;
}

int decode_emcy_checked(const CanFrame& f) {
  Emergency m, m2;
  const bool ok = decode_emcy(f, m);
  FUZZ_CHECK(decode_emcy(fuzz::with_garbage_past_dlc(f), m2) == ok);
  if (!ok) return 0;
  check_accepted(f);
  FUZZ_CHECK(same(m, m2));
  FUZZ_CHECK(valid_node_id(m.node) && f.id == 0x080u + m.node && f.dlc == 8);
  FUZZ_CHECK(emcy_code_name(m.error_code) != nullptr);
  const CanFrame e = encode_emcy(m);
  FUZZ_CHECK(fuzz::same_frame(e, f));
  Emergency m3;
  FUZZ_CHECK(decode_emcy(e, m3) && same(m3, m));
  return 1;
}

int decode_sdo_checked(const CanFrame& f, bool from_server) {
  SdoMessage m, m2;
  std::uint8_t node = 0, node2 = 0;
  const bool ok = decode_sdo(f, from_server, m, node);
  FUZZ_CHECK(decode_sdo(fuzz::with_garbage_past_dlc(f), from_server, m2, node2) == ok);
  if (!ok) return 0;
  check_accepted(f);
  FUZZ_CHECK(same(m, m2) && node == node2);
  FUZZ_CHECK(valid_node_id(node) && f.id == (from_server ? 0x580u : 0x600u) + node && f.dlc == 8);
  // The kinds each side can receive.
  switch (m.kind) {
    case SdoKind::download_request: case SdoKind::upload_request: FUZZ_CHECK(!from_server); break;
    case SdoKind::download_response: case SdoKind::upload_response: FUZZ_CHECK(from_server); break;
    case SdoKind::abort: break;
    default: FUZZ_CHECK(!"SdoKind out of range");
  }
  const bool carries_data = m.kind == SdoKind::download_request || m.kind == SdoKind::upload_response;
  FUZZ_CHECK(m.size <= 4);
  FUZZ_CHECK(carries_data || m.size == 0);
  FUZZ_CHECK((m.value & ~size_mask(m.size)) == 0);
  FUZZ_CHECK(carries_data || m.kind == SdoKind::abort || m.value == 0);
  if (m.kind == SdoKind::abort) FUZZ_CHECK(sdo_abort_text(m.value) != nullptr);

  // Decode then encode: the bytes the decoder reads are reproduced, the rest is 0.
  const CanFrame e = encode_sdo(m, node, from_server);
  FUZZ_CHECK(e.id == f.id && e.dlc == 8 && !e.rtr);
  std::uint8_t cmd_mask = 0xFF;  // upload request, download response: reserved bits must be (and were) 0
  int data_bytes = 0;            // of bytes 4..7
  if (carries_data) {
    const bool s = (f.data[0] & 0x01) != 0;
    cmd_mask = static_cast<std::uint8_t>(0xE3 | (s ? 0x0C : 0x00));  // ccs/scs, e, s, n if s; bit 4 unused
    data_bytes = m.size == 0 ? 4 : m.size;
  } else if (m.kind == SdoKind::abort) {
    cmd_mask = 0xE0;
    data_bytes = 4;
  }
  FUZZ_CHECK((e.data[0] & cmd_mask) == (f.data[0] & cmd_mask));
  FUZZ_CHECK((e.data[0] & ~cmd_mask & 0xFF) == 0);
  for (int k = 1; k < 4; ++k) FUZZ_CHECK(e.data[static_cast<std::size_t>(k)] == f.data[static_cast<std::size_t>(k)]);
  for (int k = 0; k < 4; ++k) {
    const std::size_t b = static_cast<std::size_t>(4 + k);
    FUZZ_CHECK(k < data_bytes ? e.data[b] == f.data[b] : e.data[b] == 0);
  }
  SdoMessage m3;
  std::uint8_t node3 = 0;
  FUZZ_CHECK(decode_sdo(e, from_server, m3, node3) && same(m3, m) && node3 == node);
  return 1;
}

bool same(const SdoSegmented& a, const SdoSegmented& b) {
  return a.kind == b.kind && a.index == b.index && a.subindex == b.subindex && a.size_indicated == b.size_indicated &&
         a.size == b.size && a.toggle == b.toggle && a.last == b.last && a.count == b.count &&
         std::memcmp(a.data, b.data, a.count) == 0;
}

bool initiate(SdoSegmentedKind k) {
  return k == SdoSegmentedKind::download_initiate || k == SdoSegmentedKind::upload_initiate_response;
}
bool segment(SdoSegmentedKind k) {
  return k == SdoSegmentedKind::download_segment || k == SdoSegmentedKind::upload_segment;
}
bool from_server_kind(SdoSegmentedKind k) {
  return k == SdoSegmentedKind::upload_initiate_response || k == SdoSegmentedKind::download_segment_response ||
         k == SdoSegmentedKind::upload_segment;
}

int decode_sdo_segmented_checked(const CanFrame& f, bool from_server) {
  SdoSegmented m, m2;
  std::uint8_t node = 0, node2 = 0;
  const bool ok = decode_sdo_segmented(f, from_server, m, node);
  FUZZ_CHECK(decode_sdo_segmented(fuzz::with_garbage_past_dlc(f), from_server, m2, node2) == ok);
  if (!ok) return 0;
  check_accepted(f);
  FUZZ_CHECK(same(m, m2) && node == node2);
  FUZZ_CHECK(valid_node_id(node) && f.id == (from_server ? 0x580u : 0x600u) + node && f.dlc == 8);
  FUZZ_CHECK(static_cast<int>(m.kind) <= static_cast<int>(SdoSegmentedKind::upload_segment));
  FUZZ_CHECK(from_server_kind(m.kind) == from_server);
  FUZZ_CHECK(m.count <= 7 && (segment(m.kind) || m.count == 0));
  FUZZ_CHECK(initiate(m.kind) || (m.index == 0 && m.subindex == 0 && !m.size_indicated && m.size == 0));
  FUZZ_CHECK(m.size_indicated || m.size == 0);
  FUZZ_CHECK(!initiate(m.kind) || !m.toggle);
  FUZZ_CHECK(segment(m.kind) || !m.last);
  // Decode then encode: the bytes the decoder reads are reproduced, the rest is 0.
  const CanFrame e = encode_sdo_segmented(m, node);
  FUZZ_CHECK(e.id == f.id && e.dlc == 8 && !e.rtr);
  FUZZ_CHECK(e.data[0] == f.data[0]);  // every bit of the command byte is a field or a reserved 0
  for (std::size_t k = 1; k < 8; ++k) {
    bool read = false;
    if (initiate(m.kind)) read = k <= 3 || m.size_indicated;
    if (segment(m.kind)) read = k <= m.count;
    FUZZ_CHECK(read ? e.data[k] == f.data[k] : e.data[k] == 0);
  }
  SdoSegmented m3;
  std::uint8_t node3 = 0;
  FUZZ_CHECK(decode_sdo_segmented(e, from_server, m3, node3) && same(m3, m) && node3 == node);
  return 1;
}

// Encode then decode, from fields taken from the record.
void check_encoders(const fuzz::Record& r) {
  const auto& d = r.frame.data;
  const std::uint8_t node = static_cast<std::uint8_t>(1 + d[1] % kMaxNodeId);

  static constexpr NmtCommand kCommands[] = {NmtCommand::start, NmtCommand::stop, NmtCommand::enter_pre_operational,
                                             NmtCommand::reset_node, NmtCommand::reset_communication};
  const NmtFrame nmt{kCommands[d[0] % 5], static_cast<std::uint8_t>(d[1] & 0x7F)};
  NmtFrame nmt2;
  FUZZ_CHECK(decode_nmt(encode_nmt(nmt), nmt2) && nmt2.command == nmt.command && nmt2.node == nmt.node);

  const std::uint8_t counter = static_cast<std::uint8_t>(d[2] % 241);  // CiA 301: 1..240, 0 = none
  std::uint8_t counter2 = 0xEE;
  FUZZ_CHECK(decode_sync(encode_sync(counter), counter2) && counter2 == counter);

  static constexpr NmtState kStates[] = {NmtState::boot_up, NmtState::stopped, NmtState::operational,
                                         NmtState::pre_operational};
  const Heartbeat hb{node, kStates[d[0] % 4]};
  Heartbeat hb2;
  FUZZ_CHECK(decode_heartbeat(encode_heartbeat(hb), hb2) && hb2.node == hb.node && hb2.state == hb.state);

  Emergency em;
  em.node = node;
  em.error_code = static_cast<std::uint16_t>(d[2] | d[3] << 8);
  em.error_register = d[4];
  for (int i = 0; i < 5; ++i) em.manufacturer[i] = d[static_cast<std::size_t>(3 + i)];
  Emergency em2;
  FUZZ_CHECK(decode_emcy(encode_emcy(em), em2) && same(em2, em));

  SdoMessage m;
  m.kind = static_cast<SdoKind>(r.ctl % 5);
  m.index = static_cast<std::uint16_t>(d[2] | d[3] << 8);
  m.subindex = d[4];
  m.value = static_cast<std::uint32_t>(d[4] | d[5] << 8 | d[6] << 16) | static_cast<std::uint32_t>(d[7]) << 24;
  m.size = static_cast<std::uint8_t>(d[0] % 6);  // 5: more than expedited carries, clamped to 4
  const bool server = m.kind == SdoKind::download_response || m.kind == SdoKind::upload_response ||
                      (m.kind == SdoKind::abort && (r.ctl & 0x8) != 0);
  SdoMessage want;
  want.kind = m.kind;
  want.index = m.index;
  want.subindex = m.subindex;
  if (m.kind == SdoKind::download_request || m.kind == SdoKind::upload_response) {
    want.size = m.size > 4 ? 4 : m.size;
    want.value = m.value & size_mask(want.size);
  } else if (m.kind == SdoKind::abort) {
    want.value = m.value;
  }
  SdoMessage got;
  std::uint8_t got_node = 0;
  FUZZ_CHECK(decode_sdo(encode_sdo(m, node, server), server, got, got_node) && same(got, want) && got_node == node);

  SdoSegmented g;
  g.kind = static_cast<SdoSegmentedKind>(r.ctl % 6);
  if (initiate(g.kind)) {
    g.index = m.index;
    g.subindex = m.subindex;
    g.size_indicated = (d[0] & 1) != 0;
    g.size = g.size_indicated ? m.value : 0;
  } else {
    g.toggle = (d[0] & 2) != 0;
  }
  if (segment(g.kind)) {
    g.last = (d[0] & 4) != 0;
    g.count = static_cast<std::uint8_t>(d[1] % 8);
    for (int i = 0; i < g.count; ++i) g.data[i] = d[static_cast<std::size_t>(1 + i)];
  }
  SdoSegmented g2;
  FUZZ_CHECK(decode_sdo_segmented(encode_sdo_segmented(g, node), from_server_kind(g.kind), g2, got_node) &&
             same(g2, g) && got_node == node);

  // get_le / put_le
  CanFrame f;
  put_le(f, 2, 4, m.value);
  FUZZ_CHECK(get_le(f, 2, 4) == m.value && get_le(f, 3, 2) == ((m.value >> 8) & 0xFFFF));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::size_t n = fuzz::record_count(size);
  for (std::size_t i = 0; i < n; ++i) {
    const fuzz::Record r = fuzz::record_at(data, i);
    const CanFrame& f = r.frame;
    const int accepted = decode_nmt_checked(f) + decode_sync_checked(f) + decode_heartbeat_checked(f) +
                         decode_emcy_checked(f) + decode_sdo_checked(f, true) + decode_sdo_checked(f, false) +
                         decode_sdo_segmented_checked(f, true) + decode_sdo_segmented_checked(f, false);
    FUZZ_CHECK(accepted <= 1);
    check_encoders(r);
  }
  return 0;
}
