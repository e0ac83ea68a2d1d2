// The drives of a whole robot on CANopen: one EmulatedDrive per joint over
// one or more buses (a bus group), moving one plant in LOCK-STEP with the
// firmware's SYNC, so a HIL run's result does not depend on the host's speed
// (under QEMU's TCG a cycle's frames take milliseconds; ../shared/DESIGN.md).
//
// The convention reproduces sim::InProcessBus exactly. The in-process bus, at
// the read of cycle k+1, steps the plant one period with the torque written
// in cycle k, then samples. On CAN the firmware's cycle k reads the TPDOs of
// SYNC k, computes, sends its RPDOs and then one SYNC per bus (after that
// bus's RPDOs). So when SYNC k+1 has arrived on EVERY bus of the group (all
// RPDOs of cycle k are in), the emulator:
//  (0) actuates the synchronous RPDO data received since SYNC k (CiA 301:
//      written into each drive's dictionary now);
//  (1) if any drive was live (operation enabled or quick stop active) over
//      the period just ended, steps the plant once, per joint with: the target
//      torque (per mille -> N m by joint_torque(), cut at 0x6072, which is at
//      most the drive's own limit) for operation-enabled drives in mode 10
//      (0 N m in any other mode); the quick-stop velocity loop for drives in
//      quick stop active; the holding brake for the others. No live drive: no
//      step (plant time frozen, every brake holds), once the joints are at
//      rest (a brake engaged on a moving joint, by a fault or disable voltage,
//      first stops it, slipping at its holding torque: the plant steps until
//      every |qd| < 1e-6 rad/s);
//  (2) applies each drive's controlword (state transitions) and the
//      automatic transitions (12 at standstill, 14);
//  (3) samples position_counts() / velocity_counts() of the plant state and
//      torque_per_mille() of the motor torque just applied into 0x6064 /
//      0x606C / 0x6077, and the statusword into 0x6041;
//  (4) sends every enabled TPDO (NMT operational, every n-th SYNC for
//      transmission type n).
// (DriveEmulatorOptions::rpdo_delay = 1 steps with the torque of the RPDOs
// before SYNC k instead: a real drive's actuation at the next SYNC.)
// The SYNC at which a drive becomes enabled therefore does not step (it was
// switched on, not enabled, over the period before): the firmware's first
// enabled sample is the initial posture at plant time 0, as the in-process
// bus's first read. A quick stop or fault on one drive does not stop the plant
// for the others. Encoder quantisation and torque saturation happen only in
// hal/canopen/joint_map.hpp's conversions, the same the firmware uses.
//
// Events between SYNCs (a fault, a timeout's reaction, an NMT command, an SDO
// controlword) change a drive's state at once; the period in which they fall
// is stepped with the state the drive has at the SYNC that ends it.
//
// Holding brake: the joint is FROZEN, not sprung: the brake torque is the
// constraint torque that keeps the joint at rest where the brake engaged,
// computed from the plant's own dynamics (M qdd + h = tau) with the other
// joints' torques given, and saturated at the brake's holding torque (beyond
// it the brake slips and grips again where the joint is). Why not a stiff PD
// hold: a PD stiff enough not to sag visibly under gravity, held over a 1 ms
// period (zero-order hold), is unstable on light joints (the Panda's wrist has
// 1/100 of the shoulder's inertia, and the coupling of M makes it worse)
// unless tuned per joint and per posture; the constraint torque is exact at
// the start of each period and needs no tuning. Drift within a period is
// corrected in the next (a deadbeat on the joint's velocity and half the
// position error per period). The quick stop's velocity loop is solved the
// same way, with the deceleration ramp as the prescribed acceleration and the
// drive's max torque as the limit (DriveParameters says why).
//
// Several buses: CanIface has no multiplexed wait, so service() drains every
// bus without waiting, then waits on one bus at a time for at most
// poll_slice; a frame on another bus waits at most that long. One bus: it
// waits on it until the next timer or the deadline.
//
// Nothing allocates after setup(); no exceptions.
#pragma once

#include <array>
#include <cstdint>

#include "osftde/hal/can/can_iface.hpp"
#include "osftde/hal/canopen/joint_map.hpp"
#include "osftde/sim/emulated_drive.hpp"
#include "osftde/sim/rigid_body_plant.hpp"

namespace osftde::sim {

// The plant as the emulator sees it (a thin virtual edge, so the emulator is
// not a template over the robot).
struct EmulatedPlant {
  virtual ~EmulatedPlant() = default;
  virtual int dof() const = 0;
  // One control period with `tau` [N m] held (zero-order hold).
  virtual void step(const double* tau) = 0;
  virtual void state(double* q, double* qd) const = 0;
  virtual double time() const = 0;
  // At the current state: the mass matrix (row major, dof x dof) and the
  // bias h = b(q, qd) + g(q) + friction(qd), so that M qdd + h = tau.
  virtual void dynamics(double* mass_matrix, double* bias) const = 0;
};

// EmulatedPlant over a RigidBodyPlant (planar or spatial); the plant is the
// caller's and must outlive the adapter.
template <typename Plant>
class PlantAdapter final : public EmulatedPlant {
 public:
  static constexpr int N = Plant::N;
  explicit PlantAdapter(Plant& plant) : plant_(plant) {}
  int dof() const override { return N; }
  void step(const double* tau) override {
    Vec<double, N> t;
    for (int i = 0; i < N; ++i) t(i) = tau[i];
    plant_.step(t);
  }
  void state(double* q, double* qd) const override {
    for (int i = 0; i < N; ++i) {
      q[i] = plant_.q()(i);
      qd[i] = plant_.qd()(i);
    }
  }
  double time() const override { return plant_.time(); }
  void dynamics(double* mass_matrix_out, double* bias) const override {
    const auto& model = plant_.config().model;
    typename Plant::Kinematics kin;
    osftde::forward_kinematics(model, plant_.q(), kin);
    const Mat<double, N, N> m = osftde::mass_matrix(model, kin);
    const Vec<double, N> h = osftde::nonlinear_effects(model, kin, plant_.qd()) + plant_.config().friction.torque(plant_.qd());
    for (int i = 0; i < N; ++i) {
      bias[i] = h(i);
      for (int j = 0; j < N; ++j) mass_matrix_out[i * N + j] = m(i, j);
    }
  }
  Plant& plant() { return plant_; }

 private:
  Plant& plant_;
};

// N independent rotors (1..DriveEmulator::kMaxJoints), inertia `inertia`
// [kg m^2] each at the joint, no gravity, no friction: J qdd = tau, integrated
// exactly over the period (constant tau). The load of the HIL timing mode.
class RotorPlant final : public EmulatedPlant {
 public:
  static constexpr int kMax = 12;  // DriveEmulator::kMaxJoints (asserted below)
  RotorPlant(int joints, double period, double inertia = 0.01)
      : n_(joints < 1 ? 1 : joints > kMax ? kMax : joints), period_(period), inertia_(inertia) {}
  int dof() const override { return n_; }
  void step(const double* tau) override {
    for (int i = 0; i < n_; ++i) {
      const double a = tau[i] / inertia_;
      q_[i] += qd_[i] * period_ + 0.5 * a * period_ * period_;
      qd_[i] += a * period_;
    }
    time_ += period_;
  }
  void state(double* q, double* qd) const override {
    for (int i = 0; i < n_; ++i) {
      q[i] = q_[i];
      qd[i] = qd_[i];
    }
  }
  double time() const override { return time_; }
  void dynamics(double* mass_matrix, double* bias) const override {
    for (int i = 0; i < n_; ++i) {
      bias[i] = 0.0;
      for (int j = 0; j < n_; ++j) mass_matrix[i * n_ + j] = i == j ? inertia_ : 0.0;
    }
  }

 private:
  int n_;
  double period_, inertia_, time_ = 0.0;
  double q_[kMax] = {}, qd_[kMax] = {};
};

struct DriveEmulatorOptions {
  double period = 1e-3;  // the plant's control period [s]
  DriveParameters drive{};  // every drive's tuning (unless setup() is given one per joint)
  hal::TimeNs poll_slice = 200 * hal::kNsPerUs;  // several buses: longest wait on one
  // When a target torque acts. 0: over the period that ends at the next SYNC
  // (the in-process bus's zero-order hold, which HIL runs are compared with);
  // 1: from the next SYNC on, one period later, as a real CiA 402 drive
  // actuates a synchronous RPDO (sim::JointMapBus models the same delay).
  int rpdo_delay = 0;
};

// A fault to inject at a SYNC cycle (command line: --fault, see parse_fault_spec).
struct FaultSpec {
  enum class Kind : std::uint8_t { fault, silence, bus_off, drop, delay, bad_dlc, unknown_cob, mode_refused };
  int joint = 0;                 // 0-based
  Kind kind = Kind::fault;
  double value = 0.0;            // fault: EMCY code; drop: fraction; delay: cycles
  std::uint32_t seed = 1;        // drop
  std::uint64_t start_cycle = 0; // applied once this many SYNC cycles have completed
  std::uint64_t end_cycle = 0;   // persistent kinds: cleared then (0 = never)
};
const char* to_string(FaultSpec::Kind k);
// "JOINT:KIND[=VALUE][@START[-END]]", JOINT 1-based; KIND fault[=code]
// (default 0x2310), silence, bus-off, drop=FRACTION[,SEED], delay=CYCLES,
// bad-dlc, unknown-cob, mode-refused (0x6060 written and answered but not
// taken: the drive stays in its old mode); START/END in SYNC cycles. E.g. "2:fault=0x2310@500",
// "1:drop=0.1,7@0-1000", "3:silence@200-400". False on a malformed spec.
bool parse_fault_spec(const char* text, FaultSpec& out);

struct EmulatorCounters {
  std::uint64_t syncs = 0;              // SYNC frames received, every bus
  std::uint64_t cycles = 0;             // SYNC cycles completed (SYNC on every bus)
  std::uint64_t incomplete_cycles = 0;  // a bus saw a second SYNC before another bus saw one: run anyway
  std::uint64_t plant_steps = 0;
  std::uint64_t rx_nmt = 0, rx_sdo = 0, rx_rpdo = 0, rx_heartbeat = 0;
  std::uint64_t rx_unknown = 0;         // frames no drive took (unknown COB-ID)
  std::uint64_t rx_errors = 0;          // receive() returned bus_off or error
  std::uint64_t tx_tpdo = 0, tx_sdo = 0, tx_heartbeat = 0, tx_emcy = 0;
  std::uint64_t tx_malformed = 0, tx_suppressed = 0, tx_dropped = 0, tx_failed = 0;
  std::uint64_t rpdo_length_errors = 0;
  std::uint64_t sdo_aborts = 0, faults_injected = 0;
  std::uint64_t heartbeat_timeouts = 0, rpdo_timeouts = 0, quick_stops = 0, faults = 0;
};

class DriveEmulator {
 public:
  static constexpr int kMaxJoints = 12;
  static constexpr int kMaxBuses = 4;
  static constexpr int kMaxScheduledFaults = 16;

  // Checks the joint map (validate_map: nodes unique per bus, buses below
  // bus_count, every bus used) and that the plant has one joint per channel;
  // each drive gets options.drive or parameters[joint] (a holding torque of 0
  // becomes the joint's torque limit). False with error() on a bad setup.
  bool setup(EmulatedPlant& plant, const hal::canopen::JointChannel* joints, int joint_count,
             hal::CanIface* const* buses, int bus_count, const DriveEmulatorOptions& options = {},
             const DriveParameters* parameters = nullptr);
  const char* error() const { return error_; }

  // Every drive powers up (boot-up messages), brakes holding the plant's posture.
  void power_on();

  // Receives and dispatches until `deadline` (the buses' clock): NMT, SDO,
  // RPDO, heartbeats to the drives, SYNC to the lock-step cycle; produces
  // heartbeats and timeouts on time. Returns true at the deadline, false
  // earlier when a bus returned timeout before the time it was asked to wait
  // for (the VirtualCanBus never waits; a failing interface neither): then
  // everything pending has been handled.
  bool service(hal::TimeNs deadline);
  // When the drives next need service() without a frame arriving (a
  // heartbeat to produce, a deadline to check, a fault reaction to end);
  // INT64_MAX if never. For a virtual-time hook that lets time pass event by
  // event instead of jumping to its deadline.
  hal::TimeNs next_deadline() const;

  bool schedule_fault(const FaultSpec& f);

  int joints() const { return joint_count_; }
  int buses() const { return bus_count_; }
  EmulatedDrive& drive(int joint) { return drives_[static_cast<std::size_t>(joint)]; }
  const EmulatedDrive& drive(int joint) const { return drives_[static_cast<std::size_t>(joint)]; }
  const EmulatedPlant& plant() const { return *plant_; }
  std::uint64_t cycles() const { return counters_.cycles; }
  // Emulator counters plus the sum of every drive's.
  EmulatorCounters counters() const;
  hal::TimeNs now() const { return buses_[0]->now(); }

 private:
  void dispatch(int bus, const hal::CanFrame& f);
  void on_sync(int bus);
  void run_cycle();
  void apply_scheduled_faults();
  void poll_drives(hal::TimeNs now);
  bool prescribed_torques(const double* q, const double* qd, const JointActuation* act, double* tau,
                          bool* saturated) const;

  EmulatedPlant* plant_ = nullptr;
  std::array<EmulatedDrive, kMaxJoints> drives_{};
  int joint_count_ = 0;
  std::array<hal::CanIface*, kMaxBuses> buses_{};
  int bus_count_ = 0;
  DriveEmulatorOptions options_{};
  std::array<double, kMaxJoints> delayed_torque_{};  // rpdo_delay 1: the torque of the RPDO before
  std::array<bool, kMaxBuses> sync_seen_{};
  int wait_bus_ = 0;
  struct Scheduled {
    FaultSpec spec{};
    bool started = false, ended = false;
  };
  std::array<Scheduled, kMaxScheduledFaults> scheduled_{};
  int scheduled_count_ = 0;
  EmulatorCounters counters_{};
  const char* error_ = "";
};
static_assert(RotorPlant::kMax == DriveEmulator::kMaxJoints, "a rotor per emulated drive");

}  // namespace osftde::sim
