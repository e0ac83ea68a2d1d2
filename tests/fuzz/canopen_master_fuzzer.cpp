// libFuzzer target: the CANopen master's frame handling
// (hal/canopen/master.hpp, CanOpenMaster) over fake CAN interfaces whose
// receive() returns the fuzzer's frames: each cycle sync and bring_up, once
// that is done collect and write, and poll every few cycles, on virtual time.
//
// Input (fuzz_frames.hpp records):
//   record 0 is the configuration, not a frame:
//     data[0] bit 0  full TPDO1 (with torque actual) instead of the lean one,
//                    the firmware's default (3 drives with full TPDO1 on one bus
//                    at 1 kHz are 103.5 % bus load: the master refuses them)
//             bit 1  two buses (paper arm: joint 0 on bus 0, joints 1-2 on bus 1;
//                    Panda: joints 0-3 on bus 0, 4-6 on bus 1)
//             bit 2  the Panda's joint map (7 drives) instead of the paper arm's (3)
//             bit 3  control period 2 ms instead of 1 ms
//     data[1]        cycles after bring-up until the request becomes quick stop (0: never)
//     data[2]        cycles after that until it becomes disable (0: never)
//     data[3..4]     the commanded joint torque, int16 / 256 N m, every joint;
//     data[5]        0xFF: NaN instead, 0xFE: +inf
//     data[6]        poll() every 1 + data[6] % 16 cycles
//   every further record is one receive() on whichever bus asks next:
//     ctl bits 0-1   the receive's result: 0 ok (the frame, as is, dlc and
//                    all: the fake applies no filter and no dlc clamp), 1 timeout
//                    (virtual time jumps to the deadline), 2 bus_off (the
//                    interface's state becomes bus-off until the next ok), 3 error
//     ctl bits 2-3   virtual time advanced before it: 0, 100 us, 1 ms, 100 ms
//   once the records are used up every receive() times out at its deadline.
// FUZZ_TRACE=1 in the environment prints one line per cycle (to replay a
// reproducer: ./fuzz_canopen_master <file>).
// Checked: no crash, no hang (every receive either consumes a record or
// moves time to its deadline; the run stops a few idle cycles after the last
// record), and after every cycle:
//  - every frame the master sends is one it may send and decodes with the
//    codecs: NMT, SYNC (only once it has sent NMT start), its heartbeat
//    (pre-operational or operational), SDO requests (expedited, segmented)
//    and aborts (timeout, toggle bit, size) to a configured node of that bus,
//    RPDO1 to a configured node
//    with a CiA 402 command word and a torque within the drive's 0x6072;
//  - error() is a valid MasterError, error_text() is terminated, failed
//    bring-up <=> an error, done => none;
//  - each drive's state is decode_statusword(statusword) and a valid enum,
//    its NMT state valid, its samples finite, its device name terminated,
//    its EMCY history as long as it should be, its reports terminated;
//  - malformed + unexpected + EMCY counts <= frames delivered;
//  - drives().all_enabled => every drive operation enabled.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "fuzz_frames.hpp"
#include "osftde/hal/canopen/master.hpp"
#include "osftde/sim/robot_joint_maps.hpp"

namespace {

using namespace osftde;
using namespace osftde::hal;
using namespace osftde::hal::canopen;
namespace cia = osftde::hal::cia402;

constexpr TimeNs kAdvance[4] = {0, 100 * kNsPerUs, kNsPerMs, 100 * kNsPerMs};

struct Feed {
  const std::uint8_t* data = nullptr;
  std::size_t records = 0;
  std::size_t next = 1;  // record 0 is the configuration
  TimeNs now = kNsPerS;
  std::uint64_t delivered = 0;
  bool nmt_started = false;  // the master sent NMT start (to any node, on any bus)
  bool exhausted() const { return next >= records; }
};

class FakeIface final : public CanIface {
 public:
  FakeIface(Feed& feed, const MasterConfig& config, int bus) : feed_(feed), config_(config), bus_(bus) {}

  CanResult send(const CanFrame& f, TimeNs) override {
    check_sent(f);
    NmtFrame m;
    if (f.id == 0 && decode_nmt(f, m) && m.command == NmtCommand::start) feed_.nmt_started = true;
    if (state_ == CanBusState::bus_off) return CanResult::bus_off;
    ++stats_.tx_frames;
    return CanResult::ok;
  }

  CanResult receive(CanFrame& out, TimeNs deadline) override {
    if (feed_.exhausted()) {
      wait_until(deadline);
      return CanResult::timeout;
    }
    const fuzz::Record r = fuzz::record_at(feed_.data, feed_.next++);
    feed_.now += kAdvance[(r.ctl >> 2) & 3];
    switch (r.ctl & 3) {
      case 0:
        out = r.frame;
        out.stamp = feed_.now;
        state_ = CanBusState::error_active;
        ++feed_.delivered;
        ++stats_.rx_frames;
        return CanResult::ok;
      case 1:
        wait_until(deadline);
        return CanResult::timeout;
      case 2:
        state_ = CanBusState::bus_off;
        return CanResult::bus_off;
      default:
        return CanResult::error;
    }
  }

  bool set_filters(const CanFilter* filters, std::size_t count) override {
    FUZZ_CHECK(count <= kMaxFilters && (count == 0 || filters != nullptr));
    return true;
  }
  CanBusState state() const override { return state_; }
  const CanStats& stats() const override { return stats_; }
  TimeNs now() const override { return feed_.now; }

 private:
  void wait_until(TimeNs deadline) {
    ++stats_.rx_timeouts;
    if (feed_.now < deadline) feed_.now = deadline;
  }

  int drive_on_this_bus(std::uint8_t node) const {
    for (int d = 0; d < config_.drives; ++d) {
      const JointChannel& c = config_.channel[static_cast<std::size_t>(d)];
      if (c.bus == bus_ && c.node == node) return d;
    }
    return -1;
  }

  // What the master may put on the bus.
  void check_sent(const CanFrame& f) const {
    FUZZ_CHECK(f.id <= 0x7FF && f.dlc <= 8 && !f.rtr);
    if (f.id == 0) {
      NmtFrame m;
      FUZZ_CHECK(decode_nmt(f, m));
      FUZZ_CHECK(m.node == 0 || drive_on_this_bus(m.node) >= 0);
      return;
    }
    if (f.id == static_cast<std::uint32_t>(Function::sync)) {
      std::uint8_t counter = 0;
      FUZZ_CHECK(decode_sync(f, counter));
      FUZZ_CHECK(feed_.nmt_started);  // no SYNC before the drives are started
      return;
    }
    if (f.id == cob_id(Function::heartbeat, config_.master_node)) {
      Heartbeat h;
      FUZZ_CHECK(decode_heartbeat(f, h));
      FUZZ_CHECK(h.state == NmtState::operational || h.state == NmtState::pre_operational);
      return;
    }
    if (const std::uint8_t node = node_of(Function::sdo_rx, f.id)) {
      SdoMessage m;
      SdoSegmented g;
      std::uint8_t n = 0;
      if (decode_sdo(f, false, m, n)) {
        FUZZ_CHECK(m.kind == SdoKind::upload_request || m.kind == SdoKind::download_request ||
                   (m.kind == SdoKind::abort &&
                    (m.value == sdo_abort::timeout || m.value == sdo_abort::toggle_bit ||
                     m.value == sdo_abort::out_of_memory || m.value == sdo_abort::length_mismatch)));
      } else {
        FUZZ_CHECK(decode_sdo_segmented(f, false, g, n));  // a segment request (upload) or a segment (download)
      }
      FUZZ_CHECK(n == node && drive_on_this_bus(node) >= 0);
      return;
    }
    if (const std::uint8_t node = node_of(Function::rpdo1, f.id)) {
      const int d = drive_on_this_bus(node);
      FUZZ_CHECK(d >= 0);
      std::uint32_t v[8] = {};
      FUZZ_CHECK(unpack_pdo(kRpdo1, f, v));
      const std::uint32_t cw = v[0];
      FUZZ_CHECK(cw == cia::cw::cmd_disable_voltage || cw == cia::cw::cmd_quick_stop || cw == cia::cw::cmd_shutdown ||
                 cw == cia::cw::cmd_switch_on || cw == cia::cw::cmd_enable_operation || cw == cia::cw::cmd_fault_reset);
      const std::int32_t per_mille = as_signed(v[1], 16);
      const std::int32_t limit = config_.channel[static_cast<std::size_t>(d)].max_torque_per_mille;
      FUZZ_CHECK(per_mille >= -limit && per_mille <= limit);
      return;
    }
    FUZZ_CHECK(!"the master sent a frame it has no business sending");
  }

  Feed& feed_;
  const MasterConfig& config_;
  int bus_;
  CanBusState state_ = CanBusState::error_active;
  CanStats stats_{};
};

bool valid_nmt(NmtState s) {
  return s == NmtState::boot_up || s == NmtState::stopped || s == NmtState::operational ||
         s == NmtState::pre_operational;
}

void check_master(const CanOpenMaster& master, BringUp b, const Feed& feed) {
  const MasterError e = master.error();
  FUZZ_CHECK(static_cast<int>(e) <= static_cast<int>(MasterError::send_failed));
  FUZZ_CHECK(to_string(e)[0] != '?');
  FUZZ_CHECK(std::memchr(master.error_text(), '\0', 160) != nullptr);
  FUZZ_CHECK((b == BringUp::failed) == (e != MasterError::none));
  const MasterConfig& c = master.config();
  for (int i = 0; i < c.drives; ++i) {
    const DriveView& v = master.drive(i);
    FUZZ_CHECK(static_cast<int>(v.state) <= static_cast<int>(cia::State::unknown));
    FUZZ_CHECK(v.state == cia::decode_statusword(v.statusword) || (v.statusword == 0 && v.state == cia::State::unknown));
    FUZZ_CHECK(valid_nmt(v.nmt));
    FUZZ_CHECK(!v.configured || b == BringUp::done);
    FUZZ_CHECK(std::memchr(v.device_name, '\0', sizeof v.device_name) != nullptr);
    // The EMCY history: at most kEmcyHistory readable, the newest first; no
    // error code from nothing; the reports fit their buffer, terminated.
    FUZZ_CHECK(v.emcy_count <= feed.delivered);
    EmcyRecord r;
    int kept = 0;
    while (v.emcy(kept, r)) ++kept;
    FUZZ_CHECK(kept == (v.emcy_count < kEmcyHistory ? static_cast<int>(v.emcy_count) : kEmcyHistory));
    FUZZ_CHECK(v.emcy_count > 0 || (v.last_emcy == 0 && v.fault_cause.code == 0));
    char line[160];
    FUZZ_CHECK(master.drive_report(i, line, sizeof line) > 0 && std::memchr(line, '\0', sizeof line) != nullptr);
    FUZZ_CHECK(master.fault_report(i, line, sizeof line) >= 0 && std::memchr(line, '\0', sizeof line) != nullptr);
    FUZZ_CHECK(std::isfinite(master.position(i)) && std::isfinite(master.velocity(i)) &&
               std::isfinite(master.torque_actual(i)));
  }
  const BusStats& s = master.stats();
  FUZZ_CHECK(std::uint64_t{s.malformed_frames} + s.unexpected_frames + s.emergencies <= feed.delivered);
  const DriveSummary sum = master.drives();
  if (sum.all_enabled) {
    FUZZ_CHECK(b == BringUp::done);
    for (int i = 0; i < c.drives; ++i) FUZZ_CHECK(master.drive(i).state == cia::State::operation_enabled);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Feed feed;
  feed.data = data;
  feed.records = fuzz::record_count(size);
  if (feed.records == 0) return 0;
  const fuzz::Record head = fuzz::record_at(data, 0);
  const auto& h = head.frame.data;

  const bool panda = (h[0] & 0x4) != 0, two_buses = (h[0] & 0x2) != 0;
  const sim::RobotJointMap map = sim::robot_joint_map(panda ? sim::Robot::panda : sim::Robot::paper_3dof, 1,
                                                      two_buses ? (panda ? 4 : 1) : -1);
  MasterConfig config;
  config.drives = map.joints;
  for (int i = 0; i < map.joints; ++i) config.channel[static_cast<std::size_t>(i)] = map.channel[static_cast<std::size_t>(i)];
  config.buses = sim::robot_bus_count(map);
  config.lean_tpdo1 = (h[0] & 0x1) == 0;
  if ((h[0] & 0x8) != 0) config.period = 2 * kNsPerMs;
  const int quick_stop_at = h[1], disable_after = h[2];
  double torque = static_cast<std::int16_t>(h[3] | h[4] << 8) / 256.0;
  if (h[5] == 0xFF) torque = std::numeric_limits<double>::quiet_NaN();
  if (h[5] == 0xFE) torque = std::numeric_limits<double>::infinity();
  const int poll_every = 1 + h[6] % 16;

  FakeIface bus0(feed, config, 0), bus1(feed, config, 1);
  CanIface* ifaces[2] = {&bus0, &bus1};
  CanOpenMaster master(ifaces, config);
  static const bool trace = std::getenv("FUZZ_TRACE") != nullptr;
  if (trace) std::fprintf(stderr, "master: %s '%s'\n", to_string(master.error()), master.error_text());
  if (master.error() != MasterError::none) {
    // Only the bus-load check may refuse these joint maps (too many drives or
    // full TPDO1s for one bus at this rate).
    FUZZ_CHECK(master.error() == MasterError::bus_overload);
    return 0;
  }
  double torques[kMaxDrives];
  for (double& t : torques) t = torque;

  const std::size_t max_cycles = 2 * feed.records + 16;
  int idle = 0, done_cycles = 0;
  for (std::size_t cycle = 0; cycle < max_cycles; ++cycle) {
    const std::size_t before = feed.next;
    const TimeNs t = feed.now;
    // As the control task: SYNC first (a no-op until NMT start), then the bring-up step.
    master.sync(t);
    const BringUp b = master.bring_up(t);
    if (b == BringUp::done) {
      DriveRequest r = DriveRequest::enable;
      if (quick_stop_at != 0 && done_cycles >= quick_stop_at) r = DriveRequest::quick_stop;
      if (quick_stop_at != 0 && disable_after != 0 && done_cycles >= quick_stop_at + disable_after)
        r = DriveRequest::disable;
      master.request(r);
      const BusResult cr = master.collect(t + config.period / 2);
      FUZZ_CHECK(static_cast<int>(cr) <= static_cast<int>(BusResult::fault));
      const BusResult wr = master.write(torques);
      FUZZ_CHECK(wr != BusResult::rejected || !std::isfinite(torque));
      ++done_cycles;
    }
    if (cycle % static_cast<std::size_t>(poll_every) == 0) master.poll(feed.now);
    check_master(master, b, feed);
    if (trace) {
      std::fprintf(stderr, "cycle %zu t=%lld ms record %zu/%zu bring_up=%d error=%s '%s' states", cycle,
                   static_cast<long long>(feed.now / kNsPerMs), feed.next, feed.records, static_cast<int>(b),
                   to_string(master.error()), master.error_text());
      for (int i = 0; i < config.drives; ++i) std::fprintf(stderr, " %s", cia::to_string(master.drive(i).state));
      const BusStats& st = master.stats();
      std::fprintf(stderr, " malformed=%u unexpected=%u emcy=%u timeouts=%u\n", st.malformed_frames,
                   st.unexpected_frames, st.emergencies, st.timeouts);
    }
    if (b == BringUp::failed) break;  // final: nothing consumes frames any more
    if (feed.now < t + config.period) feed.now = t + config.period;
    if (feed.exhausted() && feed.next == before && ++idle > 3) break;
  }
  return 0;
}
