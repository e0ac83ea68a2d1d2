// The CANopen master of the firmware: brings CiA 402 drives up over one or
// more CAN interfaces and runs the cyclic synchronous torque exchange.
//
// Bring-up (polled once per tick, each step bounded by a deadline): NMT reset
// communication and the drives' boot-up messages; per drive, by SDO (its
// SdoClient: expedited, or segmented where the drive answers so), the
// identity checks (0x1000 device type, 0x6502 supports cst, 0x6076 rated
// torque and 0x608F encoder against the joint map), the 0x1008 device name
// (optional; for the diagnostics), the torque limit 0x6072,
// mode 0x6060 = 10, the interpolation period 0x60C2, the reactions 0x6007 and
// 0x605A, the heartbeats 0x1016/0x1017, the PDO mappings by the CiA 301
// procedure (disable, sub0 = 0, entries, sub0 = n, enable) with transmission
// type 1 and the RPDO deadline 0x1400:5; then NMT start, one SYNC (sync()
// sends it, and again every 10 periods while a drive has not answered), and
// once a drive has answered it with its TPDO1, 0x6061 (the mode display) is
// read back and must be 10: a drive may switch modes only at a SYNC, so it is
// checked there, before any enable. The cyclic SYNCs start with the tick after
// bring-up is done.
// The CiA 402 enable sequence follows through the RPDO controlword, one step
// per SYNC (next_controlword).
//
// The cycle: sync() sends SYNC on every bus (after that bus's RPDOs of the
// previous cycle, so a drive applies them at this SYNC); collect() waits, bus
// by bus, until every drive's TPDOs of this cycle are in or the deadline
// passes, handling heartbeats, EMCY and late SDO answers on the way; write()
// sends each drive's RPDO (controlword for the requested state, target torque
// in per mille of rated torque). poll() (slow rate) produces the firmware's
// heartbeat and checks the drives' heartbeats (after reading every frame
// already received: a heartbeat counts from when the master reads it) and
// every bus's state.
//
// A step whose SDO timeout expires is aborted on the bus (0x05040000) before
// bring-up fails. EMCYs are kept per drive (the newest kEmcyHistory, and the
// one that caused a fault: an error reset does not overwrite it).
//
// Nothing allocates after construction; nothing throws; every failure is a
// state with a message (error()).
#pragma once

#include <array>
#include <cstdint>

#include "osftde/hal/actuator_bus.hpp"
#include "osftde/hal/can/can_iface.hpp"
#include "osftde/hal/canopen/cia402.hpp"
#include "osftde/hal/canopen/joint_map.hpp"
#include "osftde/hal/canopen/pdo.hpp"
#include "osftde/hal/canopen/protocol.hpp"
#include "osftde/hal/canopen/sdo_client.hpp"

namespace osftde::hal::canopen {

constexpr int kMaxDrives = 16;
constexpr int kMaxBuses = 4;

struct MasterConfig {
  int drives = 0;
  std::array<JointChannel, kMaxDrives> channel{};
  int buses = 1;
  TimeNs period = kNsPerMs;               // control period (SYNC period)
  double bitrate = 1e6;                   // for the bus-load check [bit/s]
  bool lean_tpdo1 = false;                // TPDO1 without torque actual (see pdo.hpp)
  std::uint8_t master_node = 0x7F;        // the firmware's own node id (its heartbeat)
  std::uint16_t master_heartbeat_ms = 50; // firmware heartbeat producer time
  std::uint16_t drive_heartbeat_ms = 50;  // 0x1017 written to every drive
  std::uint16_t drive_consumer_ms = 250;  // 0x1016:1: a drive quick-stops after this much firmware silence
  std::uint16_t rpdo_timeout_ms = 100;    // 0x1400:5: a drive quick-stops after this long without RPDO
  TimeNs heartbeat_timeout = 250 * kNsPerMs;  // the firmware's consumer time for drive heartbeats
  TimeNs sdo_timeout = 250 * kNsPerMs;
  TimeNs boot_timeout = 3 * kNsPerS;      // reset communication -> every boot-up message
  cia402::QuickStopOption quick_stop_option = cia402::QuickStopOption::quick_stop_ramp;
  cia402::AbortConnectionOption abort_connection = cia402::AbortConnectionOption::quick_stop;
};

enum class MasterError : std::uint8_t {
  none = 0, invalid_config, bus_overload, no_boot_up, sdo_timeout, sdo_abort, wrong_device, mismatch, no_tpdo,
  send_failed,
};
const char* to_string(MasterError e);

// What a bring-up SDO step checks in the drive's answer (a read), or where the
// value it writes comes from (a write). A failed equal / all_bits_set check is
// a wrong device, a failed joint-map or mode check a mismatch.
enum class StepCheck : std::uint8_t {
  none = 0,              // read: any value is taken; write: the step's value as it is
  equal = 1,             // read: exactly the step's value (0x1000 device type)
  all_bits_set = 2,      // read: every bit of the step's value set (0x6502 supported drive modes)
  rated_torque = 3,      // read: the joint map's rated torque in mN m (0x6076)
  encoder = 4,           // read: the joint map's counts per turn (0x608F:1)
  joint_max_torque = 5,  // write: the joint map's max torque in per mille (0x6072)
  plus_node_id = 6,      // write: the step's value + the drive's node id (PDO COB-IDs)
  mode_display = 7,      // read: INTEGER8 (one byte or no size indicated) equal to the step's value (0x6061)
  device_name = 8,       // read: a VISIBLE_STRING into DriveView::device_name (0x1008); optional: a drive
                         // that aborts it (has no such object) keeps an empty name, a longer one is cut
};
const char* to_string(StepCheck c);

// One EMCY as the master received it (CiA 301 7.2.7).
struct EmcyRecord {
  std::uint16_t code = 0;           // 0x0000: error reset / no error
  std::uint8_t error_register = 0;  // the drive's 0x1001, as the EMCY carried it
  TimeNs stamp = 0;                 // when the master read it (its bus's clock)
};
constexpr int kEmcyHistory = 4;  // EMCYs kept per drive: the newest

// The per-drive view, as diagnostics and tests read it.
struct DriveView {
  NmtState nmt = NmtState::boot_up;
  bool booted = false;
  cia402::State state = cia402::State::unknown;
  std::uint16_t statusword = 0;
  std::int32_t position = 0, velocity = 0;
  std::int16_t torque_actual = 0;
  TimeNs last_heartbeat = 0;
  bool heartbeat_lost = false;  // its heartbeat timed out, or it booted again after bring-up
  bool rebooted = false;        // booted again after bring-up: lost for good (its configuration is gone)
  std::uint16_t last_emcy = 0;   // the newest error code other than 0x0000: an error reset does not overwrite it
  std::uint32_t emcy_count = 0;  // every EMCY, error resets too
  // The newest kEmcyHistory EMCYs, error resets too (a ring: read it with emcy()).
  std::array<EmcyRecord, kEmcyHistory> emcy_ring{};
  // The EMCY that caused the drive's present (or last) fault: the newest
  // error EMCY that no error reset followed when the statusword first showed
  // fault reaction active or fault, else the first error EMCY after that.
  // code 0: none known (the drive sent none).
  EmcyRecord fault_cause{};
  bool configured = false;
  // 0x1008 manufacturer device name as read at bring-up (segmented or
  // expedited upload), NUL-terminated; at most kSdoMaxTransfer characters.
  char device_name[kSdoMaxTransfer + 1] = {};

  // The k-th newest EMCY received (k = 0 the newest); false past the history.
  bool emcy(int k, EmcyRecord& out) const {
    if (k < 0 || k >= kEmcyHistory || static_cast<std::uint32_t>(k) >= emcy_count) return false;
    out = emcy_ring[static_cast<std::size_t>((emcy_count - 1u - static_cast<std::uint32_t>(k)) % kEmcyHistory)];
    return true;
  }
};

class CanOpenMaster {
 public:
  // `ifaces[b]` is bus b; the master does not own them. A config that is not
  // valid (joint map, or a bus load above 100 % in the worst case) puts the
  // master in MasterError::invalid_config / bus_overload: bring_up() fails.
  CanOpenMaster(CanIface* const* ifaces, const MasterConfig& config);

  BringUp bring_up(TimeNs now);
  void request(DriveRequest r) { request_ = r; }
  DriveSummary drives() const;
  void sync(TimeNs release);
  // Collects this cycle's TPDOs. Returns ok (all in), timeout (some missing by
  // the deadline, or from a drive whose heartbeat is lost, which is not waited
  // for; per-drive validity says which), fault (a bus is off).
  BusResult collect(TimeNs deadline);
  // One RPDO per drive: the controlword toward the requested state and the
  // target torque (SI joint torque, converted and saturated by the joint map).
  BusResult write(const double* torque);
  void poll(TimeNs now);
  TimeNs now() const { return ifaces_[0]->now(); }

  // This cycle's samples in SI units (valid where valid(i)).
  double position(int i) const { return joint_position(config_.channel[i], views_[i].position); }
  double velocity(int i) const { return joint_velocity(config_.channel[i], views_[i].velocity); }
  double torque_actual(int i) const { return joint_torque(config_.channel[i], views_[i].torque_actual); }
  bool valid(int i) const { return fresh_[i] == need_; }
  TimeNs stamp(int i) const { return stamp_[i]; }
  const DriveView& drive(int i) const { return views_[i]; }
  const MasterConfig& config() const { return config_; }
  const BusStats& stats() const { return stats_; }
  MasterError error() const { return error_; }
  // A one-line account of the error: which drive, which object, what the drive said.
  const char* error_text() const { return error_text_; }
  // A one-line account of drive i for diagnostics: bus, node, device name,
  // NMT and CiA 402 states, the EMCY that caused its fault (if one is known),
  // its EMCY history newest first. Returns the length snprintf would write.
  int drive_report(int i, char* out, std::size_t size) const;
  // For a drive-fault stop: drive i's fault and what caused it ("cause not
  // reported" without an EMCY); 0 (nothing written) if drive i is not in
  // fault and never was since bring-up.
  int fault_report(int i, char* out, std::size_t size) const;
  // Worst-case bus load of the configured exchange, per bus (bus_load.hpp).
  double bus_utilisation(int bus) const { return utilisation_[bus]; }

  // The NMT command to every drive (e.g. stop at shutdown); sent at once.
  void nmt_all(NmtCommand c);

  // After the control loop: every drive to switch on disabled (torque off,
  // the brake on), then NMT pre-operational to all. A drive applies an RPDO
  // only at the next SYNC, so the disable goes out as write + SYNC, then the
  // TPDOs are awaited (until every drive whose heartbeat is not lost has sent
  // them, at most a quarter of the time to `deadline`, the bus's clock); again
  // one period later while a drive is not yet switch on disabled (or fault),
  // until `deadline` or a bus is off. poll() runs in each attempt. Without it a drive that was still in quick stop
  // active (a stop timeout; quick-stop options 5..8) would only get the NMT
  // command, which does not change its CiA 402 state.
  struct ShutDown {
    bool disabled = false;  // every live drive reported switch on disabled or fault
    int cycles = 0;         // SYNC cycles it took
  };
  ShutDown shut_down(TimeNs deadline);

 private:
  enum class Phase : std::uint8_t { idle, booting, configuring, starting, done, failed };
  struct SdoStep {
    bool write;
    std::uint16_t index;
    std::uint8_t sub;
    std::uint8_t size;
    std::uint32_t value;   // to write, or expected (read)
    StepCheck check;
  };
  static constexpr int kMaxSteps = 48;

  void build_steps();
  void fail(MasterError e, int drive, const char* what, std::uint32_t code = 0);
  void drain(TimeNs deadline, int bus, bool until_complete);
  // Every received frame, by kind: a TPDO (sample), NMT error control (heartbeat),
  // EMCY, an SDO response (bring-up); anything else is counted.
  void dispatch(const CanFrame& f, int bus);
  void on_tpdo(const CanFrame& f, int bus, std::uint8_t node);
  void on_heartbeat(const Heartbeat& hb, int bus);
  void on_emcy(const Emergency& e, int bus);
  void on_sdo_response(const CanFrame& f, int bus, std::uint8_t node);
  // The drive's pending step is complete (its read checked): the next one.
  void step_done(int d);
  void count_undecoded(const CanFrame& f);
  // The answer to a read step (value and size of the upload) against its
  // check; false: the drive failed (fail() called).
  bool check_read(int d, const SdoStep& s, std::uint32_t value, std::size_t size);
  bool send(int bus, const CanFrame& f, TimeNs deadline);
  int drive_of(int bus, std::uint8_t node) const;
  // Every drive of `bus` has sent this cycle's TPDOs (skip_lost: or lost its heartbeat).
  bool bus_complete(int bus, bool skip_lost) const;
  void issue_sdo(int d, TimeNs now);

  std::array<CanIface*, kMaxBuses> ifaces_{};
  MasterConfig config_;
  PdoMapping tpdo1_{};
  Phase phase_ = Phase::idle;
  DriveRequest request_ = DriveRequest::disable;
  MasterError error_ = MasterError::none;
  char error_text_[160] = "";
  TimeNs phase_deadline_ = 0;
  std::array<SdoStep, kMaxSteps> steps_{};
  int step_count_ = 0;
  int start_step_ = 0;                          // the first step after NMT start
  std::array<int, kMaxDrives> step_{};          // next bring-up step per drive
  std::array<bool, kMaxDrives> sdo_pending_{};
  std::array<SdoClient, kMaxDrives> sdo_{};     // the SDO client of each drive's channel
  std::array<std::array<std::uint8_t, 4>, kMaxDrives> sdo_value_{};  // the value a step writes or reads
  std::array<bool, kMaxDrives> started_{};      // a TPDO1 came after NMT start
  int start_syncs_ = 0;                         // SYNCs sent in the starting phase
  TimeNs last_start_sync_ = 0;
  std::array<TimeNs, kMaxDrives> sdo_deadline_{};
  std::array<DriveView, kMaxDrives> views_{};
  std::array<std::uint8_t, kMaxDrives> fresh_{};  // bit 0 TPDO1, bit 1 TPDO2 this cycle
  std::array<TimeNs, kMaxDrives> stamp_{};
  std::array<bool, kMaxDrives> fault_reset_edge_{};
  // EMCY bookkeeping for fault_cause: the newest error EMCY, whether no
  // error reset came after it, whether a fault still waits for its cause.
  std::array<EmcyRecord, kMaxDrives> last_error_{};
  std::array<bool, kMaxDrives> error_active_{};
  std::array<bool, kMaxDrives> cause_pending_{};
  std::array<bool, kMaxDrives> faulted_{};  // was in fault since bring-up
  std::array<double, kMaxBuses> utilisation_{};
  std::uint8_t need_ = 0x3;
  TimeNs last_master_heartbeat_ = 0;
  bool bus_off_ = false;
  bool synced_ = false;  // a SYNC went out this cycle
  BusStats stats_{};
};

// The actuator bus of hal/actuator_bus.hpp over the master, for N joints in
// the controller's Scalar.
template <typename Scalar, int N>
class CanOpenBus {
 public:
  static_assert(N <= kMaxDrives, "more joints than the master carries");
  explicit CanOpenBus(CanOpenMaster& master) : master_(master) {}

  BringUp bring_up(TimeNs now) { return master_.bring_up(now); }
  void request(DriveRequest r) { master_.request(r); }
  DriveSummary drives() const { return master_.drives(); }
  void sync(TimeNs release) {
    release_ = release;
    master_.sync(release);
  }
  void poll(TimeNs now) { master_.poll(now); }
  TimeNs now() const { return master_.now(); }
  const BusStats& stats() const { return master_.stats(); }

  BusResult collect(JointSample<Scalar, N>& out, TimeNs deadline) {
    const BusResult r = master_.collect(deadline);
    out.stamp = release_;
    out.valid = true;
    out.fault_bits = 0;
    for (int i = 0; i < N; ++i) {
      const auto& v = master_.drive(i);
      auto& j = out.joint[static_cast<std::size_t>(i)];
      j.valid = master_.valid(i);
      j.drive_state = static_cast<std::uint8_t>(v.state);
      j.stamp = master_.stamp(i);
      out.valid = out.valid && j.valid;
      if (v.state == cia402::State::fault || v.state == cia402::State::fault_reaction_active)
        out.fault_bits |= 1u << i;
      out.joints.q(i) = static_cast<Scalar>(master_.position(i));
      out.joints.qd(i) = static_cast<Scalar>(master_.velocity(i));
    }
    return r;
  }

  BusResult write(const Vec<Scalar, N>& torque) {
    std::array<double, kMaxDrives> t{};
    for (int i = 0; i < N; ++i) t[static_cast<std::size_t>(i)] = static_cast<double>(torque(i));
    return master_.write(t.data());
  }

 private:
  CanOpenMaster& master_;
  TimeNs release_ = 0;
};

}  // namespace osftde::hal::canopen
