// One emulated CiA 402 servo drive on CANopen (CiA 301): what a small torque
// drive does on the bus, so the firmware's master can be tested against it
// over vcan (drive_emulator) or the in-memory VirtualCanBus (unit tests).
//
//  - Object dictionary: one fixed table (object_table()), values kept as raw
//    bits of the object's data type; sim/drives/osftde_drive.eds describes
//    exactly this table (a unit test compares them).
//  - NMT (CiA 301 7.2.8): boot-up message at power-on, then pre-operational;
//    start / stop / enter pre-operational; reset node (every object to its
//    default, the CiA 402 state machine restarts) and reset communication
//    (0x1000-0x1FFF to defaults), each followed by a boot-up message. SDO in
//    pre-operational and operational, PDOs in operational only, EMCY in
//    pre-operational and operational, in stopped only NMT and the heartbeat.
//  - SDO server with the abort codes of CiA 301 table 22: expedited transfers,
//    and segmented ones (CiA 301 7.2.4.3.5-.9, written here from the
//    standard's frame layouts, not with the master's client codec) for the
//    strings 0x1008-0x100A and 0x2001 and for any object a client chooses to
//    download in segments; a toggle bit that did not alternate is aborted
//    (0x05030000); block transfers are not (0x05040001). PDO mapping by the
//    CiA 301 procedure (7.5.2.35/36); PDOs packed and unpacked by the
//    configured mapping.
//  - CiA 402 state machine (transition numbers of CiA 402-2 fig. 8), cyclic
//    synchronous torque (0x6060 = 10), quick stop per 0x605A, the abort
//    connection reaction 0x6007 on a heartbeat or RPDO timeout.
//  - Fault injection: a fault now, silence, bus-off, TPDO drops and delays,
//    malformed frames.
//
// The drive does not own a plant: DriveEmulator steps the robot's plant in
// lock-step with SYNC and hands each drive its joint's state (see
// drive_emulator.hpp for the exact convention). A drive reports what actuates
// its joint over a period (actuation()): the target torque, its quick-stop
// velocity loop, or its holding brake.
//
// Nothing allocates after configure(); no exceptions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "osftde/hal/can/can_iface.hpp"
#include "osftde/hal/canopen/cia402.hpp"
#include "osftde/hal/canopen/joint_map.hpp"
#include "osftde/hal/canopen/objects.hpp"
#include "osftde/hal/canopen/pdo.hpp"
#include "osftde/hal/canopen/protocol.hpp"

namespace osftde::sim {

// EDS AccessType of an object (const: read only, and never changes).
enum class Access : std::uint8_t { ro, wo, rw, constant };
const char* to_string(Access a);

// Where an object's default value comes from (the EDS writes the first two
// as DefaultValue=0x... and DefaultValue=$NODEID+0x...).
enum class DefaultFrom : std::uint8_t {
  fixed,       // the value in the table
  node_id,     // table value + node id (the predefined connection set's COB-IDs)
  joint_map,   // the joint's channel (0x6072, 0x6076, 0x608F:1): differs per joint
};

struct ObjectEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  hal::canopen::DataType type = hal::canopen::DataType::unsigned8;
  Access access = Access::ro;
  bool pdo_mappable = false;
  std::uint32_t value = 0;          // raw bits, size_of(type) bytes (INTEGER16 -1 is 0xFFFF); a string: its length
  std::uint32_t default_value = 0;  // resolved for this drive (node id, joint map applied); a string: its length
  DefaultFrom default_from = DefaultFrom::fixed;
  const char* name = "";            // the EDS ParameterName
  const char* text = nullptr;       // a VISIBLE_STRING's default (the EDS DefaultValue); nullptr otherwise
};

// The longest string object of the emulated drive [bytes]: what a segmented
// download to it may carry (longer: abort 0x06070012).
constexpr std::size_t kMaxTextBytes = 32;
constexpr int kTextObjects = 4;  // 0x1008, 0x1009, 0x100A, 0x2001

// 0x2000, manufacturer specific, write only: writing an error code raises
// that fault now (as inject_fault()). For HIL tests over SDO (cansend).
constexpr std::uint16_t kFaultInjectionObject = 0x2000;
// 0x2001, manufacturer specific, VISIBLE_STRING rw: a label the integrator
// gives the joint (at most kMaxTextBytes), written and read back by SDO.
constexpr std::uint16_t kJointLabelObject = 0x2001;
// The drive's 0x1008 manufacturer device name (12 characters: uploaded in
// two segments), 0x1009 hardware version, 0x100A software version.
constexpr const char* kDeviceName = "OSFTDE drive";
constexpr const char* kHardwareVersion = "emulated";
constexpr const char* kSoftwareVersion = "osftde-sim 1";
// CiA 301 EMCY 0x8140: recovered from bus off.
constexpr std::uint16_t kEmcyRecoveredFromBusOff = 0x8140;

// Drive tuning, joint side.
struct DriveParameters {
  // Quick stop: the drive's velocity loop ramps the joint's velocity to zero
  // at this deceleration, its torque saturated at the drive's max torque
  // (0x6072). The loop is taken as ideal (stiff), its torque the one the
  // plant's dynamics need (DriveEmulator computes it): a geared servo's
  // velocity loop is stiff relative to the link dynamics (the rotor inertia
  // counts gear^2 times). Why not a decentralised tau = -k qd: under gravity
  // it settles at qd = g / k instead of standstill; with an integrator added,
  // the inertial coupling of a plant without rotor inertia bounds its
  // bandwidth, at 1 kHz zero-order hold, to about 20 rad/s over the workspace
  // (eigenvalues of M^-1 diag(M) up to 38 for the paper arm, 56 for the
  // Panda), and its slow coupled modes took 0.3-0.37 s to stop the paper arm
  // from 0.8-1.4 rad/s at 25 rad/s (tried here).
  double quick_stop_deceleration = 10.0;  // [rad/s^2]: 1 rad/s stops in 0.1 s
  double standstill_velocity = 0.01;      // [rad/s]: quick stop done below it (transition 12)
  // Holding brake, engaged whenever the drive is not operation enabled or
  // quick stop active. 0 = the joint's torque limit (JointChannel::torque_limit()).
  double brake_holding_torque = 0.0;      // [N m]
};

// What actuates a joint over one control period.
enum class Actuation : std::uint8_t {
  torque,         // the motor, with `torque`
  velocity_loop,  // the motor, ramping the velocity down at `deceleration` (quick stop), at most `torque_limit`
  brake,          // the holding brake, keeping the joint at `hold_position`, at most `torque_limit`
};
struct JointActuation {
  Actuation kind = Actuation::brake;
  double torque = 0.0;          // [N m], torque
  bool limited = false;         // torque: the target torque was cut by 0x6072
  double deceleration = 0.0;    // [rad/s^2], velocity_loop ramping down; 0: holding `hold_position`
  double hold_position = 0.0;   // [rad], brake, and velocity_loop at standstill (0x605A = 5..8)
  double torque_limit = 0.0;    // [N m], velocity_loop: 0x6072; brake: the holding torque
};

struct DriveCounters {
  std::uint64_t rx_nmt = 0, rx_sdo = 0, rx_rpdo = 0, rx_heartbeat = 0;
  std::uint64_t rx_ignored = 0;          // addressed to this drive but not acted on (NMT state, bus-off, rtr)
  std::uint64_t rpdo_length_errors = 0;  // RPDOs with the wrong DLC (EMCY 0x8210)
  std::uint64_t rpdo_value_errors = 0;   // mapped values out of range, not written
  std::uint64_t tx_tpdo = 0, tx_sdo = 0, tx_heartbeat = 0, tx_emcy = 0;
  std::uint64_t tx_malformed = 0;        // injected: wrong-DLC TPDOs, unknown COB-IDs
  std::uint64_t tx_suppressed = 0;       // not sent: silent or bus-off
  std::uint64_t tx_dropped = 0;          // injected TPDO drops
  std::uint64_t tx_failed = 0;           // the interface refused the frame
  std::uint64_t sdo_aborts = 0;
  std::uint64_t faults_injected = 0;
  std::uint64_t heartbeat_timeouts = 0, rpdo_timeouts = 0;
  std::uint64_t quick_stops = 0;         // entries into quick stop active
  std::uint64_t faults = 0;              // entries into fault reaction active
};

class EmulatedDrive {
 public:
  static constexpr int kTpdos = 2;
  static constexpr int kMaxTpdoDelay = 16;  // cycles

  EmulatedDrive() = default;

  // Sets the joint, its tuning and its bus; the object dictionary gets its
  // defaults. False (and nothing changed) if the channel is not valid.
  bool configure(const hal::canopen::JointChannel& channel, const DriveParameters& parameters, hal::CanIface* bus);

  // Power-up: defaults, not ready to switch on -> switch on disabled
  // (transitions 0, 1) with the brake holding joint position `q`, boot-up
  // message, pre-operational.
  void power_on(hal::TimeNs now, double q);

  // A frame received on the drive's bus, other than SYNC (DriveEmulator
  // handles SYNC): NMT, SDO request, RPDO, heartbeat. True if it was for this
  // drive.
  bool handle_frame(const hal::CanFrame& f, hal::TimeNs now);

  // Timers: heartbeat producer, heartbeat consumer and RPDO deadlines, end of
  // the fault reaction. Call at or after next_deadline().
  void poll(hal::TimeNs now);
  hal::TimeNs next_deadline() const;

  // ---- Lock-step, called by DriveEmulator at each SYNC cycle, in this order.
  // (a) CiA 301: synchronous RPDO data is actuated at the SYNC: the values
  //     received since the last SYNC are written into the dictionary.
  void latch_rpdo();
  // Operation enabled or quick stop active: the motor acts on the joint.
  bool live() const;
  // (b) What actuates the joint over the period just ended, from the state
  //     and the dictionary now (before this SYNC's controlword): operation
  //     enabled: the target torque 0x6071 in mode 10 (0 N m in any other
  //     mode), saturated at 0x6072; quick stop active: the velocity loop;
  //     otherwise the brake.
  JointActuation actuation() const;
  // (c) After the plant step: the controlword (state transitions), the
  //     automatic transitions (12 at standstill, 14), the sample into
  //     0x6064 / 0x606C / 0x6077 / 0x6041, the TPDOs. `motor_torque` is the
  //     motor's torque over the period (0 when the brake held);
  //     `torque_limited`: it was cut at a limit; `brake_slipped`: the brake
  //     torque saturated, it grips again where the joint is now.
  void complete_cycle(hal::TimeNs now, double q, double qd, double motor_torque, bool torque_limited,
                      bool brake_slipped);

  // ---- State
  hal::cia402::State state() const { return state_; }
  hal::canopen::NmtState nmt_state() const { return nmt_; }
  bool brake_engaged() const { return !live(); }
  double brake_position() const { return q_hold_; }  // [rad], where the brake engaged
  const hal::canopen::JointChannel& channel() const { return channel_; }
  const DriveParameters& parameters() const { return parameters_; }
  void set_parameters(const DriveParameters& p) { parameters_ = p; }
  std::uint8_t node() const { return channel_.node; }
  const DriveCounters& counters() const { return counters_; }

  // ---- Object dictionary
  // This drive's table (values and resolved defaults), `count` entries.
  const ObjectEntry* objects(std::size_t& count) const;
  // The table as shipped, for node `node` with default joint-map values (what
  // the EDS describes).
  static const ObjectEntry* object_table(std::size_t& count);
  // Direct read for tests and diagnostics (no SDO); false if no such entry.
  // A string object's value is its length.
  bool read_object(std::uint16_t index, std::uint8_t subindex, std::uint32_t& value) const;
  // A string object's bytes (at most `capacity`); its length, or -1 if index:sub is no string.
  int read_text(std::uint16_t index, std::uint8_t subindex, char* out, std::size_t capacity) const;

  // ---- Fault injection
  // A fault now: EMCY with `error_code` (if the NMT state allows EMCY), fault
  // reaction active (the brake engages), fault at the next SYNC cycle or
  // 1 ms later. Cleared by a fault reset (rising edge of controlword bit 7).
  void inject_fault(std::uint16_t error_code, hal::TimeNs now);
  // Stops transmitting anything (a dead transmitter); still receives and acts.
  void set_silent(bool on) { silent_ = on; }
  // Off the bus: neither transmits nor receives, as a CAN controller in
  // bus-off; on recovery EMCY 0x8140. On vcan this mimics a node that
  // vanished from the bus; it cannot mimic what a real bus-off does to the
  // others (error frames, the sender's error counters, missing ACKs): vcan has
  // no ACK and no error signalling.
  void set_bus_off(bool on, hal::TimeNs now);
  // Each TPDO frame dropped with probability `fraction` (xorshift32 from `seed`: deterministic).
  void set_tpdo_drop(double fraction, std::uint32_t seed);
  // TPDOs sent `cycles` SYNC cycles late (0..kMaxTpdoDelay); the first `cycles` SYNCs send none.
  void set_tpdo_delay(int cycles);
  // Malformed frames: every TPDO one byte short; a frame on an unconfigured COB-ID (0x380 + node) each SYNC.
  void set_tpdo_wrong_dlc(bool on) { tpdo_wrong_dlc_ = on; }
  void set_unknown_cob_id(bool on) { unknown_cob_id_ = on; }
  // 0x6060 writes are answered but not taken (a drive held in another mode, e.g.
  // by its own configuration): the mode, and so 0x6061, stay as they were.
  void set_mode_refused(bool on) { mode_refused_ = on; }
  bool silent() const { return silent_; }
  bool bus_off() const { return bus_off_; }

  static constexpr std::size_t kObjectCount = 69;

 private:
  struct PdoRuntime {
    bool valid = false;  // COB-ID bit 31 clear and a mapping
    std::uint32_t cob_id = 0;
    std::uint8_t transmission_type = 1;
    hal::canopen::PdoMapping mapping{};
    std::array<std::uint8_t, 8> slot{};  // dictionary entry of each mapped object
  };

  int find(std::uint16_t index, std::uint8_t sub) const;
  bool index_exists(std::uint16_t index) const;
  std::uint32_t get(int slot) const { return od_[static_cast<std::size_t>(slot)].value; }
  void set(int slot, std::uint32_t v) { od_[static_cast<std::size_t>(slot)].value = v; }
  std::int32_t get_signed(int slot) const;
  void load_defaults(bool communication_only);
  void rebuild_pdos();
  std::uint32_t check_value(int slot, std::uint32_t v) const;  // 0 or an SDO abort code
  std::uint32_t check_mapping_entry(bool rpdo, std::uint32_t entry) const;
  std::uint32_t sdo_upload(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size) const;
  std::uint32_t sdo_download(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size);
  // Segmented transfers: the initiate of an upload of a string, a segmented
  // download's initiate, the segments of either; the replies sent from here.
  bool sdo_upload_string(std::uint16_t index, std::uint8_t sub);
  void sdo_segmented(const hal::CanFrame& f);
  void sdo_send(const hal::CanFrame& f, bool abort);
  void sdo_abort(std::uint16_t index, std::uint8_t sub, std::uint32_t code);
  int text_of(int slot) const;  // the text storage of a string object's slot, -1 if none
  std::uint32_t write_text(int slot, const std::uint8_t* bytes, std::size_t length);
  void handle_nmt(const hal::canopen::NmtFrame& m);
  void handle_sdo(const hal::CanFrame& f);
  void handle_rpdo(const hal::CanFrame& f);
  void boot_up();
  void leave_operational();
  void apply_controlword(std::uint16_t controlword);
  void enter(hal::cia402::State s);
  void quick_stop_now();
  void abort_connection_reaction();
  void raise_error(std::uint16_t code, bool fault);
  void clear_errors();
  void send_emcy(std::uint16_t code);
  void send_tpdos();
  void send_tpdo_frame(int k, hal::CanFrame f);
  bool transmit(const hal::CanFrame& f, std::uint64_t& counter);
  bool may_emcy() const;
  std::uint16_t statusword() const;
  double torque_limit() const;  // [N m], from 0x6072
  std::uint32_t next_random();

  hal::canopen::JointChannel channel_{};
  DriveParameters parameters_{};
  hal::CanIface* bus_ = nullptr;
  std::array<ObjectEntry, kObjectCount> od_{};

  // Dictionary slots used on every cycle.
  int s_error_register_ = 0, s_controlword_ = 0, s_statusword_ = 0, s_mode_ = 0, s_mode_display_ = 0,
      s_position_ = 0, s_velocity_ = 0, s_target_torque_ = 0, s_max_torque_ = 0, s_torque_actual_ = 0,
      s_quick_stop_option_ = 0, s_abort_option_ = 0, s_producer_ = 0, s_consumer_ = 0, s_rpdo_timer_ = 0;

  // The strings' values (their lengths are the entries' values).
  std::array<int, kTextObjects> text_slot_{};
  std::array<std::array<std::uint8_t, kMaxTextBytes>, kTextObjects> text_{};
  // The one SDO transfer open on the default channel (segmented), if any.
  struct SdoTransfer {
    enum class Kind : std::uint8_t { none, upload, download } kind = Kind::none;
    int slot = -1;
    std::uint16_t index = 0;
    std::uint8_t subindex = 0;
    bool toggle = false;          // the toggle bit the next segment must have
    bool size_indicated = false;  // download: the initiate gave the size
    std::size_t size = 0;         // upload: the bytes to send; download: the size indicated
    std::size_t offset = 0;       // bytes sent / received so far
    std::array<std::uint8_t, kMaxTextBytes> data{};  // upload: the value as it was at the initiate; download: received
  } transfer_{};

  hal::canopen::NmtState nmt_ = hal::canopen::NmtState::boot_up;
  hal::cia402::State state_ = hal::cia402::State::not_ready_to_switch_on;
  std::uint16_t applied_controlword_ = 0;
  bool torque_limited_ = false;
  double q_ = 0.0, qd_ = 0.0;       // last sample [rad, rad/s]
  double q_hold_ = 0.0;             // brake position
  double q_quick_stop_ = 0.0;       // where a staying quick stop (0x605A = 5..8) holds
  bool quick_stop_holding_ = false; // ... once it reached standstill
  hal::TimeNs now_ = 0;
  hal::TimeNs fault_reaction_since_ = 0;

  PdoRuntime rpdo_{};
  std::array<PdoRuntime, kTpdos> tpdo_{};
  std::array<std::uint8_t, kTpdos> tpdo_sync_count_{};
  bool rpdo_pending_ = false;
  std::array<std::uint32_t, 8> rpdo_values_{};

  hal::TimeNs next_heartbeat_ = 0;
  bool consumer_armed_ = false;
  hal::TimeNs consumer_last_ = 0;
  bool rpdo_armed_ = false;
  hal::TimeNs rpdo_last_ = 0;

  // Fault injection.
  bool silent_ = false, bus_off_ = false, tpdo_wrong_dlc_ = false, unknown_cob_id_ = false, mode_refused_ = false;
  double drop_fraction_ = 0.0;
  std::uint32_t rng_ = 0x9E3779B9u;
  int tpdo_delay_ = 0;
  std::array<std::array<hal::CanFrame, kMaxTpdoDelay>, kTpdos> delayed_{};
  std::array<int, kTpdos> delayed_count_{};
  std::array<int, kTpdos> delayed_head_{};

  DriveCounters counters_{};
};

}  // namespace osftde::sim
