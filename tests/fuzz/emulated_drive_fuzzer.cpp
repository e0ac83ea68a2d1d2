// libFuzzer target: the emulated CiA 402 drive (sim/emulated_drive.hpp)
// receiving the fuzzer's frames: EmulatedDrive configured as the paper arm's
// joint 0 (sim/robot_joint_maps.hpp, node 1) on a sim::VirtualCanBus, a
// second endpoint on the bus capturing everything it sends.
//
// Records (fuzz_frames.hpp), in order:
//   ctl bits 0-2  virtual time advanced first: 0, 10 us, 100 us, 1 ms, 10 ms,
//                 100 ms, 1 s, 10 s; then poll() if the drive's next deadline
//                 has come (as DriveEmulator does)
//   a valid SYNC (id 0x080) runs one lock-step cycle as DriveEmulator does:
//                 latch_rpdo(), actuation(), a 1-DOF joint (inertia 0.05 kg m^2,
//                 1 ms) moved by it, plus a velocity disturbance
//                 int16(data[2..3]) * 1e-3 rad/s, then complete_cycle() (ctl
//                 bit 3: the brake slipped); any other frame goes to handle_frame().
// FUZZ_TRACE=1 in the environment prints one line per record (to replay a
// reproducer: ./fuzz_emulated_drive <file>).
// Checked (no crash, no hang), after every record:
//  - state() is one of the CiA 402 states, never unknown; the NMT state is
//    stopped, pre-operational or operational; 0x6041 decodes to state();
//    brake_engaged() == !live(); after poll(t) the next deadline is later than t;
//  - handle_frame() takes exactly the frames addressed to the drive (NMT to
//    it or to all, its SDO request COB-ID, its RPDO's, the heartbeat of its
//    consumer's producer);
//  - every frame the drive sends is a classic data frame of a COB-ID it
//    owns and decodes: boot-up / heartbeat, EMCY, SDO responses (only while
//    handling a frame), TPDOs with their mapping's length on their COB-IDs
//    (only at a SYNC);
//  - an SDO request gets exactly one answer in pre-operational and
//    operational (none to a client's abort), none in stopped; the answer has
//    the request's multiplexer; an abort code is one of CiA 301 table 22; a
//    download that is confirmed left exactly the written value (masked to the
//    object's type) in the dictionary; an upload returns the dictionary's value
//    with the object's size; a string's upload is expedited (its 1..4 bytes)
//    or segmented with its length indicated; answers of segmented transfers
//    decode as the client would read them (decode_sdo_segmented);
//  - an RPDO of the wrong length raises EMCY 0x8210.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "fuzz_frames.hpp"
#include "osftde/hal/canopen/cia402.hpp"
#include "osftde/hal/canopen/objects.hpp"
#include "osftde/hal/canopen/pdo.hpp"
#include "osftde/hal/canopen/protocol.hpp"
#include "osftde/sim/emulated_drive.hpp"
#include "osftde/sim/robot_joint_maps.hpp"
#include "osftde/sim/virtual_can.hpp"

namespace {

using namespace osftde;
namespace co = osftde::hal::canopen;
namespace cia = osftde::hal::cia402;
using hal::CanFrame;
using hal::kNsPerMs;
using hal::kNsPerUs;
using hal::TimeNs;

constexpr TimeNs kAdvance[8] = {0, 10 * kNsPerUs, 100 * kNsPerUs, kNsPerMs, 10 * kNsPerMs, 100 * kNsPerMs,
                                hal::kNsPerS, 10 * hal::kNsPerS};
constexpr double kInertia = 0.05;  // [kg m^2]
constexpr double kPeriod = 1e-3;   // [s]

enum class Context { power_on, poll, frame, sync };

struct Sent {
  int sdo_replies = 0;
  co::SdoMessage reply{};
  bool segmented_reply = false;  // the reply is a frame of a segmented transfer (`segment`)
  co::SdoSegmented segment{};
  bool emcy_pdo_length = false;
};

std::uint32_t object(const sim::EmulatedDrive& d, std::uint16_t index, std::uint8_t sub) {
  std::uint32_t v = 0;
  FUZZ_CHECK(d.read_object(index, sub, v));
  return v;
}

const sim::ObjectEntry* entry(const sim::EmulatedDrive& d, std::uint16_t index, std::uint8_t sub) {
  std::size_t n = 0;
  const sim::ObjectEntry* t = d.objects(n);
  for (std::size_t i = 0; i < n; ++i)
    if (t[i].index == index && t[i].subindex == sub) return &t[i];
  return nullptr;
}

std::uint32_t type_mask(co::DataType t) {
  const int s = co::size_of(t);
  return s >= 4 ? 0xFFFFFFFFu : (1u << (8 * s)) - 1u;
}

// Does the TPDO k configuration (as the dictionary has it now) send `f`?
bool is_tpdo(const sim::EmulatedDrive& d, int k, const CanFrame& f) {
  const std::uint32_t cob = object(d, static_cast<std::uint16_t>(co::od::tpdo_communication + k), 1);
  if ((cob & co::kPdoCobIdInvalid) != 0 || (cob & 0x7FF) != f.id) return false;
  const auto map = static_cast<std::uint16_t>(co::od::tpdo_mapping + k);
  const std::uint32_t count = object(d, map, 0);
  int bits = 0;
  for (std::uint32_t i = 1; i <= count && i <= 8; ++i) bits += co::entry_bits(object(d, map, static_cast<std::uint8_t>(i)));
  return f.dlc == (bits + 7) / 8;
}

bool known_abort(std::uint32_t code) { return std::strcmp(co::sdo_abort_text(code), "unknown abort code") != 0; }

void drain(sim::VirtualCanBus::Endpoint& tap, const sim::EmulatedDrive& d, Context ctx, Sent& sent) {
  const std::uint8_t node = d.node();
  CanFrame f;
  while (tap.receive(f, tap.now()) == hal::CanResult::ok) {
    FUZZ_CHECK(f.id <= 0x7FF && f.dlc <= 8 && !f.rtr);
    if (ctx == Context::sync && (is_tpdo(d, 0, f) || is_tpdo(d, 1, f))) continue;
    if (f.id == co::cob_id(co::Function::heartbeat, node)) {
      co::Heartbeat h;
      FUZZ_CHECK(co::decode_heartbeat(f, h) && h.node == node);
      FUZZ_CHECK(ctx != Context::sync);
      continue;
    }
    if (f.id == co::cob_id(co::Function::emcy, node)) {
      co::Emergency e;
      FUZZ_CHECK(co::decode_emcy(f, e) && e.node == node);
      if (e.error_code == co::emcy_code::pdo_length) sent.emcy_pdo_length = true;
      continue;
    }
    if (f.id == co::cob_id(co::Function::sdo_tx, node)) {
      co::SdoMessage m;
      std::uint8_t n = 0;
      FUZZ_CHECK(ctx == Context::frame);
      ++sent.sdo_replies;
      co::SdoSegmented g;
      if (co::decode_sdo_segmented(f, true, g, n)) {
        FUZZ_CHECK(n == node);
        sent.segmented_reply = true;
        sent.segment = g;
        continue;
      }
      FUZZ_CHECK(co::decode_sdo(f, true, m, n) && n == node);
      FUZZ_CHECK(m.kind != co::SdoKind::abort || known_abort(m.value));
      sent.segmented_reply = false;
      sent.reply = m;
      continue;
    }
    FUZZ_CHECK(!"the drive sent a frame on a COB-ID it does not own");
  }
}

void check_drive(const sim::EmulatedDrive& d) {
  const cia::State s = d.state();
  FUZZ_CHECK(static_cast<int>(s) < static_cast<int>(cia::State::unknown));
  const co::NmtState nmt = d.nmt_state();
  FUZZ_CHECK(nmt == co::NmtState::stopped || nmt == co::NmtState::pre_operational || nmt == co::NmtState::operational);
  FUZZ_CHECK(cia::decode_statusword(static_cast<std::uint16_t>(object(d, co::od::statusword, 0))) == s);
  FUZZ_CHECK(d.brake_engaged() == !d.live());
}

// Is `f` addressed to the drive (the frames handle_frame() must take)?
bool addressed(const sim::EmulatedDrive& d, const CanFrame& f) {
  const std::uint8_t node = d.node();
  if (f.id == 0) {
    co::NmtFrame m;
    return co::decode_nmt(f, m) && (m.node == 0 || m.node == node);
  }
  if (f.id == co::cob_id(co::Function::sdo_rx, node)) return true;
  const std::uint32_t rpdo = object(d, co::od::rpdo_communication, 1);
  const std::uint32_t mapped = object(d, co::od::rpdo_mapping, 0);
  if ((rpdo & co::kPdoCobIdInvalid) == 0 && mapped > 0 && (rpdo & 0x7FF) == f.id) return true;
  const std::uint32_t consumer = object(d, co::od::consumer_heartbeat_time, 1);
  const std::uint8_t producer = static_cast<std::uint8_t>(consumer >> 16);
  return producer != 0 && (consumer & 0xFFFF) != 0 && co::node_of(co::Function::heartbeat, f.id) == producer;
}

struct Joint {
  double q = 0.0, qd = 0.0;
};

void run_cycle(sim::EmulatedDrive& d, Joint& j, const fuzz::Record& r, TimeNs t) {
  d.latch_rpdo();
  const sim::JointActuation a = d.actuation();
  FUZZ_CHECK(d.live() == (a.kind != sim::Actuation::brake));
  double motor = 0.0;
  switch (a.kind) {
    case sim::Actuation::torque:
      FUZZ_CHECK(std::isfinite(a.torque) && std::abs(a.torque) <= d.channel().torque_limit() * (1 + 1e-12));
      j.qd += a.torque / kInertia * kPeriod;
      motor = a.torque;
      break;
    case sim::Actuation::velocity_loop:
      FUZZ_CHECK(a.deceleration >= 0.0 && std::isfinite(a.torque_limit));
      if (a.deceleration > 0.0) {
        const double dv = a.deceleration * kPeriod;
        j.qd = std::abs(j.qd) <= dv ? 0.0 : j.qd - std::copysign(dv, j.qd);
      } else {
        j.qd = 0.0;
        j.q = a.hold_position;
      }
      break;
    case sim::Actuation::brake:
      FUZZ_CHECK(std::isfinite(a.hold_position));
      j.qd = 0.0;
      j.q = a.hold_position;
      break;
    default:
      FUZZ_CHECK(!"Actuation out of range");
  }
  j.q += j.qd * kPeriod;
  j.qd += static_cast<std::int16_t>(r.frame.data[2] | r.frame.data[3] << 8) * 1e-3;
  d.complete_cycle(t, j.q, j.qd, motor, a.kind == sim::Actuation::torque && a.limited, (r.ctl & 0x8) != 0);
}

struct Rig {
  sim::VirtualCanBus bus{hal::kNsPerS};
  sim::VirtualCanBus::Endpoint* drive_end = bus.open();
  sim::VirtualCanBus::Endpoint* tap = bus.open();
  sim::EmulatedDrive drive;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto rig = std::make_unique<Rig>();  // the bus's rings are ~50 kB: not on the stack
  sim::EmulatedDrive& d = rig->drive;
  sim::VirtualCanBus::Endpoint& tap = *rig->tap;
  const sim::RobotJointMap map = sim::robot_joint_map(sim::Robot::paper_3dof);
  const co::JointChannel channel = map.channel[0];
  sim::DriveParameters p;
  p.brake_holding_torque = channel.torque_limit();
  FUZZ_CHECK(d.configure(channel, p, rig->drive_end));
  d.power_on(rig->bus.now(), 0.0);
  Sent boot;
  drain(tap, d, Context::power_on, boot);
  check_drive(d);
  Joint joint;
  static const bool trace = std::getenv("FUZZ_TRACE") != nullptr;
  auto show = [&](std::size_t i, const CanFrame& f, const char* what) {
    if (!trace) return;
    std::fprintf(stderr, "record %zu t=%lld us id=0x%03X dlc=%u %s: nmt=%s cia402=%s statusword=0x%04X q=%.6f qd=%.6f\n",
                 i, static_cast<long long>(rig->bus.now() / kNsPerUs), static_cast<unsigned>(f.id),
                 static_cast<unsigned>(f.dlc), what, co::to_string(d.nmt_state()), cia::to_string(d.state()),
                 static_cast<unsigned>(object(d, co::od::statusword, 0)), joint.q, joint.qd);
  };

  const std::size_t n = fuzz::record_count(size);
  for (std::size_t i = 0; i < n; ++i) {
    const fuzz::Record r = fuzz::record_at(data, i);
    const CanFrame& f = r.frame;
    rig->bus.advance(kAdvance[r.ctl & 7]);
    const TimeNs t = rig->bus.now();
    if (t >= d.next_deadline()) {
      d.poll(t);
      FUZZ_CHECK(d.next_deadline() > t);
      Sent s;
      drain(tap, d, Context::poll, s);
      check_drive(d);
    }

    std::uint8_t counter = 0;
    if (f.id == static_cast<std::uint32_t>(co::Function::sync)) {
      if (co::decode_sync(f, counter)) {
        run_cycle(d, joint, r, t);
        Sent s;
        drain(tap, d, Context::sync, s);
      }
      check_drive(d);
      show(i, f, "sync");
      continue;
    }

    const co::NmtState nmt_before = d.nmt_state();
    const bool for_drive = addressed(d, f);
    const std::uint64_t length_errors = d.counters().rpdo_length_errors;
    const bool handled = d.handle_frame(f, t);
    FUZZ_CHECK(handled == for_drive);
    Sent s;
    drain(tap, d, Context::frame, s);
    check_drive(d);
    show(i, f, handled ? (s.sdo_replies ? (s.reply.kind == co::SdoKind::abort ? "handled, SDO abort" : "handled, SDO answer") : "handled") : "not for it");
    if (d.counters().rpdo_length_errors != length_errors) FUZZ_CHECK(s.emcy_pdo_length);

    if (!handled || f.id != co::cob_id(co::Function::sdo_rx, d.node())) {
      FUZZ_CHECK(s.sdo_replies == 0);
      continue;
    }
    co::SdoMessage req;
    std::uint8_t node = 0;
    const bool decoded = co::decode_sdo(f, false, req, node);
    const bool answers = (nmt_before == co::NmtState::pre_operational || nmt_before == co::NmtState::operational) &&
                         !(decoded && req.kind == co::SdoKind::abort);
    FUZZ_CHECK(s.sdo_replies == (answers ? 1 : 0));
    if (!answers || !decoded) continue;  // segments and segmented initiates: their answers were decoded above
    const sim::ObjectEntry* e = entry(d, req.index, req.subindex);
    if (s.segmented_reply) {  // a string's upload: segmented, its length indicated
      FUZZ_CHECK(req.kind == co::SdoKind::upload_request && e != nullptr && e->type == co::DataType::visible_string);
      const co::SdoSegmented& g = s.segment;
      FUZZ_CHECK(g.kind == co::SdoSegmentedKind::upload_initiate_response && g.index == req.index &&
                 g.subindex == req.subindex && g.size_indicated && g.size == object(d, req.index, req.subindex));
      FUZZ_CHECK(g.size == 0 || g.size > 4);
      continue;
    }
    const co::SdoMessage& rep = s.reply;
    FUZZ_CHECK(rep.index == req.index && rep.subindex == req.subindex);
    if (rep.kind == co::SdoKind::abort) continue;
    FUZZ_CHECK(e != nullptr);
    const std::uint32_t now_value = object(d, req.index, req.subindex);
    if (e->type == co::DataType::visible_string) {  // expedited: the 1..4 bytes of the string
      char text[sim::kMaxTextBytes] = {};
      const int length = d.read_text(req.index, req.subindex, text, sizeof text);
      FUZZ_CHECK(length >= 0 && static_cast<std::uint32_t>(length) == now_value);
      std::uint32_t le = 0;
      for (int k = length < 4 ? length : 4; k-- > 0;) le = le << 8 | static_cast<std::uint8_t>(text[k]);
      if (req.kind == co::SdoKind::download_request) {
        FUZZ_CHECK(rep.kind == co::SdoKind::download_response);
        FUZZ_CHECK(now_value == (req.size == 0 ? 4u : req.size) && le == req.value);
      } else {
        FUZZ_CHECK(rep.kind == co::SdoKind::upload_response && rep.size == now_value && rep.value == le);
      }
      continue;
    }
    if (req.kind == co::SdoKind::download_request) {
      FUZZ_CHECK(rep.kind == co::SdoKind::download_response);
      FUZZ_CHECK(now_value == (req.value & type_mask(e->type)));
    } else {
      FUZZ_CHECK(req.kind == co::SdoKind::upload_request && rep.kind == co::SdoKind::upload_response);
      FUZZ_CHECK(rep.size == co::size_of(e->type) && rep.value == now_value);
    }
  }
  return 0;
}
