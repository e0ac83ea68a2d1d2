// The master's SDO client (hal/canopen/sdo_client.hpp) and the master's use of
// it at bring-up, against frames written out byte by byte from CiA 301
// 7.2.4.3 (not produced by the project's encoders): byte 0 has the command
// specifier in bits 7..5; an initiate has e in bit 1 and s in bit 0 (n in bits
// 3..2 when expedited); a segment has the toggle bit t in bit 4, n (bytes
// without data) in bits 3..1 and c (the last) in bit 0; an abort is 0x80, the
// multiplexer and the code, little endian.
#include <cstring>
#include <deque>
#include <vector>

#include "osftde/hal/canopen/master.hpp"
#include "osftde/hal/canopen/protocol.hpp"
#include "osftde/hal/canopen/sdo_client.hpp"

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
    char where[16];
    std::snprintf(where, sizeof where, "byte %d", static_cast<int>(i));
    LONGS_EQUAL_TEXT(b, f.data[i], where);
    ++i;
  }
}
using Event = SdoClient::Event;
}  // namespace

TEST_GROUP(SdoClient){};

TEST(SdoClient, SegmentedUploadOfATwelveCharacterDeviceName) {
  SdoClient c;
  std::uint8_t name[kSdoMaxTransfer] = {};
  // Initiate upload 0x1008:00 of node 5: 40 08 10 00 00 00 00 00 on 0x605.
  check_bytes(c.start_upload(5, 0x1008, 0, name, sizeof name), 0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0});
  CanFrame reply;
  // Initiate upload response, segmented (e 0), size indicated (s 1): 0x41, size 12 in bytes 4..7.
  CHECK(c.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0C, 0x00, 0x00, 0x00}), reply) == Event::send);
  // Upload segment request, ccs 3, t 0: 0x60.
  check_bytes(reply, 0x605, {0x60, 0, 0, 0, 0, 0, 0, 0});
  // Segment 1: scs 0, t 0, n 0, c 0 and 7 bytes.
  CHECK(c.on_frame(frame(0x585, {0x00, 'O', 'S', 'F', 'T', 'D', 'E', ' '}), reply) == Event::send);
  check_bytes(reply, 0x605, {0x70, 0, 0, 0, 0, 0, 0, 0});  // t 1
  // Segment 2, the last: t 1, n 2 (bytes 6, 7 carry no data: not taken), c 1: 0x15.
  CHECK(c.on_frame(frame(0x585, {0x15, 'd', 'r', 'i', 'v', 'e', 0xAA, 0xBB}), reply) == Event::done);
  CHECK_FALSE(c.busy());
  CHECK(c.segmented());
  LONGS_EQUAL(12, c.received());
  LONGS_EQUAL(12, c.size_indicated());
  MEMCMP_EQUAL("OSFTDE drive", name, 12);
  LONGS_EQUAL(0, name[12]);
  // Nothing is open now: a late segment is not this client's business.
  CHECK(c.on_frame(frame(0x585, {0x15, 'd', 'r', 'i', 'v', 'e', 0, 0}), reply) == Event::ignored);
}

TEST(SdoClient, ExpeditedAnswersAndTheFramesAsBeforeForFourBytes) {
  SdoClient c;
  std::uint8_t v[4] = {};
  CanFrame reply;
  // Read 0x1000: answer 43 00 10 00 92 01 02 00: done in one exchange.
  c.start_upload(1, 0x1000, 0, v, 4);
  CHECK(c.on_frame(frame(0x581, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}), reply) == Event::done);
  UNSIGNED_LONGS_EQUAL(0x00020192u, c.value());
  LONGS_EQUAL(4, c.size_indicated());
  CHECK_FALSE(c.segmented());
  // A one-byte answer 4F (n 3): one byte of data.
  c.start_upload(1, 0x6061, 0, v, 4);
  CHECK(c.on_frame(frame(0x581, {0x4F, 0x61, 0x60, 0x00, 0x0A, 0xFF, 0xFF, 0xFF}), reply) == Event::done);
  UNSIGNED_LONGS_EQUAL(10u, c.value());
  LONGS_EQUAL(1, c.size_indicated());
  // Another object's answer is not this transfer's; the wrong confirmation for it is malformed.
  c.start_upload(1, 0x6076, 0, v, 4);
  CHECK(c.on_frame(frame(0x581, {0x43, 0x00, 0x10, 0x00, 1, 2, 3, 4}), reply) == Event::ignored);
  CHECK(c.on_frame(frame(0x581, {0x60, 0x76, 0x60, 0x00, 0, 0, 0, 0}), reply) == Event::malformed);
  CHECK(c.on_frame(frame(0x582, {0x43, 0x76, 0x60, 0x00, 1, 2, 3, 4}), reply) == Event::ignored);  // node 2
  CHECK(c.busy());
  // Write 0x1017 = 1000 (2 bytes): 2B 17 10 00 E8 03 00 00, confirmed 60 17 10 00.
  const std::uint8_t ms[2] = {0xE8, 0x03};
  check_bytes(c.start_download(4, 0x1017, 0, ms, 2), 0x604, {0x2B, 0x17, 0x10, 0x00, 0xE8, 0x03, 0x00, 0x00});
  CHECK(c.on_frame(frame(0x584, {0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0}), reply) == Event::done);
  // The server's abort: its code.
  c.start_upload(1, 0x1008, 0, v, 4);
  CHECK(c.on_frame(frame(0x581, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x02, 0x06}), reply) == Event::server_abort);
  UNSIGNED_LONGS_EQUAL(sdo_abort::no_object, c.abort_code());
  CHECK_FALSE(c.busy());
}

TEST(SdoClient, SegmentedDownloadOfNineBytes) {
  SdoClient c;
  const std::uint8_t label[9] = {'s', 'h', 'o', 'u', 'l', 'd', 'e', 'r', '1'};
  // Initiate download 0x2001:00: ccs 1, e 0, s 1 (0x21), the size 9 in bytes 4..7.
  check_bytes(c.start_download(3, 0x2001, 0, label, 9), 0x603, {0x21, 0x01, 0x20, 0x00, 0x09, 0x00, 0x00, 0x00});
  CanFrame reply;
  CHECK(c.on_frame(frame(0x583, {0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0}), reply) == Event::send);
  // Segment 1: ccs 0, t 0, n 0, c 0 and 7 bytes.
  check_bytes(reply, 0x603, {0x00, 's', 'h', 'o', 'u', 'l', 'd', 'e'});
  // Confirmed scs 1, t 0 (0x20): segment 2, the last: t 1, n 5, c 1 = 0x1B, 2 bytes, the rest 0.
  CHECK(c.on_frame(frame(0x583, {0x20, 0, 0, 0, 0, 0, 0, 0}), reply) == Event::send);
  check_bytes(reply, 0x603, {0x1B, 'r', '1', 0, 0, 0, 0, 0});
  CHECK(c.on_frame(frame(0x583, {0x30, 0, 0, 0, 0, 0, 0, 0}), reply) == Event::done);
  CHECK_FALSE(c.busy());
  // Exactly 7 bytes: one segment, the last, n 0: 0x01.
  check_bytes(c.start_download(3, 0x2001, 0, label, 7), 0x603, {0x21, 0x01, 0x20, 0x00, 0x07, 0, 0, 0});
  CHECK(c.on_frame(frame(0x583, {0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0}), reply) == Event::send);
  check_bytes(reply, 0x603, {0x01, 's', 'h', 'o', 'u', 'l', 'd', 'e'});
  CHECK(c.on_frame(frame(0x583, {0x20, 0, 0, 0, 0, 0, 0, 0}), reply) == Event::done);
}

TEST(SdoClient, AToggleBitThatDidNotAlternateIsAbortedWith05030000) {
  SdoClient c;
  std::uint8_t name[16] = {};
  CanFrame reply;
  c.start_upload(5, 0x1008, 0, name, sizeof name);
  CHECK(c.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0}), reply) == Event::send);
  CHECK(c.on_frame(frame(0x585, {0x00, 'O', 'S', 'F', 'T', 'D', 'E', ' '}), reply) == Event::send);
  // The second segment again with t 0: abort 80 08 10 00 00 00 03 05 on the client's 0x605.
  CHECK(c.on_frame(frame(0x585, {0x05, 'd', 'r', 'i', 'v', 'e', 0, 0}), reply) == Event::client_abort);
  check_bytes(reply, 0x605, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05});
  UNSIGNED_LONGS_EQUAL(sdo_abort::toggle_bit, c.abort_code());
  CHECK_FALSE(c.busy());
  // Download: the first segment's confirmation with t 1.
  const std::uint8_t label[9] = {'s', 'h', 'o', 'u', 'l', 'd', 'e', 'r', '1'};
  c.start_download(3, 0x2001, 0, label, 9);
  CHECK(c.on_frame(frame(0x583, {0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0}), reply) == Event::send);
  CHECK(c.on_frame(frame(0x583, {0x30, 0, 0, 0, 0, 0, 0, 0}), reply) == Event::client_abort);
  check_bytes(reply, 0x603, {0x80, 0x01, 0x20, 0x00, 0x00, 0x00, 0x03, 0x05});
}

TEST(SdoClient, SizesItCannotTakeAndTheTimeoutAbort) {
  SdoClient c;
  std::uint8_t small[4] = {};
  CanFrame reply;
  // 12 bytes indicated for a 4-byte buffer: abort 0x05040005 (out of memory) at once.
  c.start_upload(5, 0x1008, 0, small, sizeof small);
  CHECK(c.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0}), reply) == Event::client_abort);
  check_bytes(reply, 0x605, {0x80, 0x08, 0x10, 0x00, 0x05, 0x00, 0x04, 0x05});
  // Truncating instead: the first 4 bytes kept, the transfer completed.
  c.start_upload(5, 0x1008, 0, small, sizeof small, /*truncate=*/true);
  CHECK(c.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0}), reply) == Event::send);
  CHECK(c.on_frame(frame(0x585, {0x00, 'O', 'S', 'F', 'T', 'D', 'E', ' '}), reply) == Event::send);
  CHECK(c.on_frame(frame(0x585, {0x15, 'd', 'r', 'i', 'v', 'e', 0, 0}), reply) == Event::done);
  LONGS_EQUAL(12, c.received());
  LONGS_EQUAL(4, c.stored());
  MEMCMP_EQUAL("OSFT", small, 4);
  // Fewer bytes than indicated by the last segment: 0x06070010.
  std::uint8_t name[16] = {};
  c.start_upload(5, 0x1008, 0, name, sizeof name);
  CHECK(c.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0}), reply) == Event::send);
  CHECK(c.on_frame(frame(0x585, {0x01, 'O', 'S', 'F', 'T', 'D', 'E', ' '}), reply) == Event::client_abort);
  check_bytes(reply, 0x605, {0x80, 0x08, 0x10, 0x00, 0x10, 0x00, 0x07, 0x06});
  // The caller's timeout: abort 0x05040000 (SDO protocol timed out) with the transfer's multiplexer.
  c.start_upload(5, 0x6076, 0, small, sizeof small);
  check_bytes(c.abort(sdo_abort::timeout), 0x605, {0x80, 0x76, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05});
  CHECK_FALSE(c.busy());
  STRCMP_EQUAL("SDO protocol timed out", sdo_abort_text(sdo_abort::timeout));
}

// ---- The master at bring-up, on a bus the test scripts ------------------

namespace {
// Hands the master the frames the test queued; with none queued, time jumps
// to the receive's deadline. Every frame the master sends is kept.
class ScriptedBus final : public CanIface {
 public:
  CanResult send(const CanFrame& f, TimeNs) override {
    sent.push_back(f);
    return CanResult::ok;
  }
  CanResult receive(CanFrame& out, TimeNs deadline) override {
    if (queue.empty()) {
      if (now_ < deadline) now_ = deadline;
      return CanResult::timeout;
    }
    out = queue.front();
    queue.pop_front();
    return CanResult::ok;
  }
  bool set_filters(const CanFilter*, std::size_t) override { return true; }
  CanBusState state() const override { return CanBusState::error_active; }
  const CanStats& stats() const override { return stats_; }
  TimeNs now() const override { return now_; }

  // The SDO requests sent to `node` since `from`.
  std::vector<CanFrame> sdo_to(std::uint8_t node, std::size_t from = 0) const {
    std::vector<CanFrame> out;
    for (std::size_t i = from; i < sent.size(); ++i)
      if (sent[i].id == 0x600u + node) out.push_back(sent[i]);
    return out;
  }

  std::deque<CanFrame> queue;
  std::vector<CanFrame> sent;
  TimeNs now_ = kNsPerS;
  CanStats stats_{};
};

MasterConfig one_drive() {
  MasterConfig cfg;
  cfg.drives = 1;
  cfg.channel[0].node = 1;
  cfg.lean_tpdo1 = true;
  return cfg;
}
}  // namespace

TEST_GROUP(MasterSdo){};

TEST(MasterSdo, ReadsTheDeviceNameInSegmentsAtBringUp) {
  ScriptedBus bus;
  CanIface* ifaces[1] = {&bus};
  CanOpenMaster m(ifaces, one_drive());
  CHECK(m.bring_up(bus.now()) == BringUp::in_progress);  // NMT reset communication
  bus.queue.push_back(frame(0x701, {0x00}));               // boot-up
  m.bring_up(bus.now());
  bus.queue.push_back(frame(0x581, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));  // 0x1000
  m.bring_up(bus.now());
  // The next step reads 0x1008: 40 08 10 00.
  check_bytes(bus.sdo_to(1).back(), 0x601, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0});
  bus.queue.push_back(frame(0x581, {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0}));
  m.bring_up(bus.now());
  check_bytes(bus.sdo_to(1).back(), 0x601, {0x60, 0, 0, 0, 0, 0, 0, 0});
  bus.queue.push_back(frame(0x581, {0x00, 'O', 'S', 'F', 'T', 'D', 'E', ' '}));
  m.bring_up(bus.now());
  check_bytes(bus.sdo_to(1).back(), 0x601, {0x70, 0, 0, 0, 0, 0, 0, 0});
  bus.queue.push_back(frame(0x581, {0x15, 'd', 'r', 'i', 'v', 'e', 0, 0}));
  m.bring_up(bus.now());
  STRCMP_EQUAL("OSFTDE drive", m.drive(0).device_name);
  // Then the next step: 0x6502.
  check_bytes(bus.sdo_to(1).back(), 0x601, {0x40, 0x02, 0x65, 0x00, 0, 0, 0, 0});
  CHECK(m.error() == MasterError::none);
}

TEST(MasterSdo, ADriveWithoutADeviceNameIsTakenAndAToggleErrorIsAbortedAndFails) {
  {
    ScriptedBus bus;
    CanIface* ifaces[1] = {&bus};
    CanOpenMaster m(ifaces, one_drive());
    m.bring_up(bus.now());
    bus.queue.push_back(frame(0x701, {0x00}));
    m.bring_up(bus.now());
    bus.queue.push_back(frame(0x581, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
    m.bring_up(bus.now());
    // 0x1008 is optional (CiA 301): "object does not exist" and bring-up goes on.
    bus.queue.push_back(frame(0x581, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x02, 0x06}));
    m.bring_up(bus.now());
    STRCMP_EQUAL("", m.drive(0).device_name);
    CHECK(m.error() == MasterError::none);
    check_bytes(bus.sdo_to(1).back(), 0x601, {0x40, 0x02, 0x65, 0x00, 0, 0, 0, 0});
  }
  ScriptedBus bus;
  CanIface* ifaces[1] = {&bus};
  CanOpenMaster m(ifaces, one_drive());
  m.bring_up(bus.now());
  bus.queue.push_back(frame(0x701, {0x00}));
  m.bring_up(bus.now());
  bus.queue.push_back(frame(0x581, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  m.bring_up(bus.now());
  bus.queue.push_back(frame(0x581, {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0}));
  bus.queue.push_back(frame(0x581, {0x10, 'O', 'S', 'F', 'T', 'D', 'E', ' '}));  // t 1 where 0 was asked
  CHECK(m.bring_up(bus.now()) == BringUp::failed);
  check_bytes(bus.sdo_to(1).back(), 0x601, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05});
  CHECK(m.error() == MasterError::sdo_abort);
  STRCMP_EQUAL("drive 0 (bus 0, node 1): read 0x1008:00, aborted by the master: abort 0x05030000 toggle bit not alternated",
               m.error_text());
}

TEST(MasterSdo, ATransferPastItsTimeoutIsAbortedWith05040000) {
  ScriptedBus bus;
  CanIface* ifaces[1] = {&bus};
  MasterConfig cfg = one_drive();
  CanOpenMaster m(ifaces, cfg);
  m.bring_up(bus.now());
  bus.queue.push_back(frame(0x701, {0x00}));
  m.bring_up(bus.now());
  bus.queue.push_back(frame(0x581, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  m.bring_up(bus.now());
  // The drive starts the name's upload and then says nothing more.
  bus.queue.push_back(frame(0x581, {0x41, 0x08, 0x10, 0x00, 0x0C, 0, 0, 0}));
  m.bring_up(bus.now());
  const TimeNs asked = bus.now();
  const std::size_t before = bus.sent.size();
  BringUp b = BringUp::in_progress;
  for (int tick = 0; tick < 1000 && b == BringUp::in_progress; ++tick) b = m.bring_up(bus.now());
  CHECK(b == BringUp::failed);
  CHECK(m.error() == MasterError::sdo_timeout);
  STRCMP_EQUAL("drive 0 (bus 0, node 1): no SDO answer for 0x1008:00", m.error_text());
  // One frame to the drive after the segment request: the abort, 80 08 10 00 00 00 04 05, once the timeout passed.
  const std::vector<CanFrame> after = bus.sdo_to(1, before);
  LONGS_EQUAL(1, after.size());
  check_bytes(after[0], 0x601, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05});
  CHECK(bus.now() - asked >= cfg.sdo_timeout);
  CHECK(bus.now() - asked <= cfg.sdo_timeout + 2 * cfg.period);
}

// ---- EMCY history and a fault's cause -----------------------------------

TEST_GROUP(MasterEmcy){};

TEST(MasterEmcy, AnErrorResetDoesNotOverwriteAFaultsCauseAndTheNewestFourAreKept) {
  ScriptedBus bus;
  CanIface* ifaces[1] = {&bus};
  CanOpenMaster m(ifaces, one_drive());
  m.bring_up(bus.now());  // the master reads the bus from here on (EMCY and TPDO1 in any phase)
  const DriveView& v = m.drive(0);
  char line[320];
  // Node 1: EMCY 0x2310 (error register 0x03), its TPDO1 (lean: statusword, position) in fault,
  // then the fault reset's EMCY 0x0000 and switch on disabled.
  bus.queue = {frame(0x081, {0x10, 0x23, 0x03, 0, 0, 0, 0, 0}), frame(0x181, {0x08, 0x02, 0, 0, 0, 0}),
               frame(0x081, {0x00, 0x00, 0x00, 0, 0, 0, 0, 0}), frame(0x181, {0x40, 0x02, 0, 0, 0, 0})};
  m.bring_up(bus.now());
  CHECK(v.state == cia402::State::switch_on_disabled);
  LONGS_EQUAL(2, v.emcy_count);
  LONGS_EQUAL(0x2310, v.last_emcy);
  LONGS_EQUAL(0x2310, v.fault_cause.code);
  LONGS_EQUAL(0x03, v.fault_cause.error_register);
  EmcyRecord r;
  CHECK(v.emcy(0, r));
  LONGS_EQUAL(0x0000, r.code);
  CHECK(v.emcy(1, r));
  LONGS_EQUAL(0x2310, r.code);
  LONGS_EQUAL(0x03, r.error_register);
  CHECK_FALSE(v.emcy(2, r));
  CHECK(m.fault_report(0, line, sizeof line) > 0);
  STRCMP_EQUAL("drive 0 (bus 0, node 1, \"\"): switch_on_disabled, caused by EMCY 0x2310 continuous over-current "
               "(error register 0x03)",
               line);
  // A fault with no error EMCY since the reset: no cause yet; the next error EMCY is it, a later one is not.
  bus.queue = {frame(0x181, {0x1F, 0x02, 0, 0, 0, 0})};  // fault reaction active
  m.bring_up(bus.now());
  LONGS_EQUAL(0, v.fault_cause.code);
  m.fault_report(0, line, sizeof line);
  STRCMP_CONTAINS("fault_reaction_active, cause not reported (no EMCY)", line);
  bus.queue = {frame(0x081, {0x11, 0x86, 0x01, 0, 0, 0, 0, 0}), frame(0x181, {0x08, 0x02, 0, 0, 0, 0}),
               frame(0x081, {0x30, 0x81, 0x11, 0, 0, 0, 0, 0})};
  m.bring_up(bus.now());
  LONGS_EQUAL(0x8611, v.fault_cause.code);
  LONGS_EQUAL(0x8130, v.last_emcy);
  // A ring of four: the newest first.
  bus.queue = {frame(0x081, {0x00, 0x00, 0x00, 0, 0, 0, 0, 0}), frame(0x181, {0x40, 0x02, 0, 0, 0, 0})};
  m.bring_up(bus.now());
  LONGS_EQUAL(5, v.emcy_count);
  const int codes[4] = {0x0000, 0x8130, 0x8611, 0x0000};
  const int registers[4] = {0x00, 0x11, 0x01, 0x00};
  for (int k = 0; k < 4; ++k) {
    CHECK(v.emcy(k, r));
    LONGS_EQUAL(codes[k], r.code);
    LONGS_EQUAL(registers[k], r.error_register);
  }
  CHECK_FALSE(v.emcy(4, r));  // 0x2310 has left the history; the last fault's cause is kept apart
  LONGS_EQUAL(0x8611, v.fault_cause.code);
  LONGS_EQUAL(0x8130, v.last_emcy);
  m.drive_report(0, line, sizeof line);
  STRCMP_EQUAL("drive 0 (bus 0, node 1, \"\"): NMT boot_up, CiA 402 switch_on_disabled, EMCY 5, fault caused by 0x8611 "
               "following error (error register 0x01); newest first: 0x0000/0x00, 0x8130/0x11, 0x8611/0x01, 0x0000/0x00",
               line);
}
