#include "osftde/sim/drive_emulator.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace osftde::sim {

namespace co = hal::canopen;
using hal::CanFrame;
using hal::CanResult;
using hal::TimeNs;

namespace {

constexpr int K = DriveEmulator::kMaxJoints;
constexpr TimeNs kNever = std::numeric_limits<TimeNs>::max();
// The brake's correction per period: qd to 0, and this fraction of the
// position error (discrete closed loop: poles of modulus 0.5).
constexpr double kBrakePositionGain = 0.5;
// Below this every joint is at rest [rad/s] (the brake's deadbeat leaves
// round-off): with no live drive the plant then stops stepping.
constexpr double kRestVelocity = 1e-6;

// Solves A x = b in place (b becomes x) for a symmetric positive definite
// n x n block A (row major in `a`, leading dimension K). False if A is not
// positive definite.
bool cholesky_solve(double* a, int n, double* b) {
  for (int j = 0; j < n; ++j) {
    double d = a[j * K + j];
    for (int k = 0; k < j; ++k) d -= a[j * K + k] * a[j * K + k];
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    a[j * K + j] = d;
    for (int i = j + 1; i < n; ++i) {
      double s = a[i * K + j];
      for (int k = 0; k < j; ++k) s -= a[i * K + k] * a[j * K + k];
      a[i * K + j] = s / d;
    }
  }
  for (int i = 0; i < n; ++i) {  // L y = b
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= a[i * K + k] * b[k];
    b[i] = s / a[i * K + i];
  }
  for (int i = n - 1; i >= 0; --i) {  // L^T x = y
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= a[k * K + i] * b[k];
    b[i] = s / a[i * K + i];
  }
  return true;
}

bool parse_number(const char* s, const char* end, double& out) {
  if (s == end) return false;
  char buf[32];
  const std::size_t n = static_cast<std::size_t>(end - s);
  if (n >= sizeof buf) return false;
  std::memcpy(buf, s, n);
  buf[n] = '\0';
  char* e = nullptr;
  const bool hex = n > 2 && buf[0] == '0' && (buf[1] == 'x' || buf[1] == 'X');
  out = hex ? static_cast<double>(std::strtoul(buf, &e, 16)) : std::strtod(buf, &e);
  return e == buf + n;
}

}  // namespace

const char* to_string(FaultSpec::Kind k) {
  switch (k) {
    case FaultSpec::Kind::fault: return "fault";
    case FaultSpec::Kind::silence: return "silence";
    case FaultSpec::Kind::bus_off: return "bus-off";
    case FaultSpec::Kind::drop: return "drop";
    case FaultSpec::Kind::delay: return "delay";
    case FaultSpec::Kind::bad_dlc: return "bad-dlc";
    case FaultSpec::Kind::unknown_cob: return "unknown-cob";
    case FaultSpec::Kind::mode_refused: return "mode-refused";
  }
  return "?";
}

bool parse_fault_spec(const char* text, FaultSpec& out) {
  FaultSpec f;
  const char* p = text;
  const char* colon = std::strchr(p, ':');
  if (colon == nullptr) return false;
  double joint = 0.0;
  if (!parse_number(p, colon, joint) || joint < 1 || joint > DriveEmulator::kMaxJoints || joint != std::floor(joint))
    return false;
  f.joint = static_cast<int>(joint) - 1;
  p = colon + 1;
  const char* at = std::strchr(p, '@');
  const char* kind_end = at != nullptr ? at : p + std::strlen(p);
  const char* eq = std::strchr(p, '=');
  if (eq != nullptr && eq > kind_end) eq = nullptr;
  const char* name_end = eq != nullptr ? eq : kind_end;
  const std::size_t len = static_cast<std::size_t>(name_end - p);
  static const FaultSpec::Kind kinds[] = {FaultSpec::Kind::fault, FaultSpec::Kind::silence, FaultSpec::Kind::bus_off,
                                          FaultSpec::Kind::drop,  FaultSpec::Kind::delay,   FaultSpec::Kind::bad_dlc,
                                          FaultSpec::Kind::unknown_cob, FaultSpec::Kind::mode_refused};
  bool known = false;
  for (FaultSpec::Kind k : kinds) {
    const char* name = to_string(k);
    if (std::strlen(name) == len && std::strncmp(name, p, len) == 0) {
      f.kind = k;
      known = true;
    }
  }
  if (!known) return false;
  const bool has_value = eq != nullptr;
  switch (f.kind) {
    case FaultSpec::Kind::fault:
      f.value = co::emcy_code::overcurrent;
      if (has_value && (!parse_number(eq + 1, kind_end, f.value) || f.value < 1 || f.value > 0xFFFF)) return false;
      break;
    case FaultSpec::Kind::drop: {
      if (!has_value) return false;
      const char* comma = std::strchr(eq + 1, ',');
      if (comma != nullptr && comma > kind_end) comma = nullptr;
      if (!parse_number(eq + 1, comma != nullptr ? comma : kind_end, f.value) || f.value < 0.0 || f.value > 1.0) return false;
      if (comma != nullptr) {
        double seed = 0.0;
        if (!parse_number(comma + 1, kind_end, seed) || seed < 0 || seed > 4294967295.0) return false;
        f.seed = static_cast<std::uint32_t>(seed);
      }
      break;
    }
    case FaultSpec::Kind::delay:
      if (!has_value || !parse_number(eq + 1, kind_end, f.value) || f.value < 1 ||
          f.value > EmulatedDrive::kMaxTpdoDelay || f.value != std::floor(f.value))
        return false;
      break;
    default:
      if (has_value) return false;
      break;
  }
  if (at != nullptr) {
    const char* dash = std::strchr(at + 1, '-');
    const char* end = at + 1 + std::strlen(at + 1);
    double start = 0.0, stop = 0.0;
    if (!parse_number(at + 1, dash != nullptr ? dash : end, start) || start < 0) return false;
    if (dash != nullptr && (!parse_number(dash + 1, end, stop) || stop <= start)) return false;
    f.start_cycle = static_cast<std::uint64_t>(start);
    f.end_cycle = static_cast<std::uint64_t>(stop);
  }
  out = f;
  return true;
}

// ---- Setup --------------------------------------------------------------

bool DriveEmulator::setup(EmulatedPlant& plant, const co::JointChannel* joints, int joint_count,
                          hal::CanIface* const* buses, int bus_count, const DriveEmulatorOptions& options,
                          const DriveParameters* parameters) {
  if (joint_count < 1 || joint_count > kMaxJoints) {
    error_ = "joint count not in 1..12";
    return false;
  }
  if (bus_count < 1 || bus_count > kMaxBuses) {
    error_ = "bus count not in 1..4";
    return false;
  }
  if (plant.dof() != joint_count) {
    error_ = "the plant does not have one joint per channel";
    return false;
  }
  for (int b = 0; b < bus_count; ++b)
    if (buses[b] == nullptr) {
      error_ = "a bus of the group is missing";
      return false;
    }
  int bad = -1;
  const co::JointMapError e = co::validate_map(joints, joint_count, bus_count, bad);
  if (e != co::JointMapError::ok) {
    error_ = co::to_string(e);
    return false;
  }
  for (int b = 0; b < bus_count; ++b) {
    bool used = false;
    for (int i = 0; i < joint_count; ++i) used = used || joints[i].bus == b;
    if (!used) {
      error_ = "a bus of the group has no drive (its SYNC would never be answered)";
      return false;
    }
  }
  if (!(options.period > 0.0)) {
    error_ = "period not positive";
    return false;
  }
  plant_ = &plant;
  joint_count_ = joint_count;
  bus_count_ = bus_count;
  options_ = options;
  for (int b = 0; b < bus_count; ++b) buses_[static_cast<std::size_t>(b)] = buses[b];

  for (int i = 0; i < joint_count; ++i) {
    DriveParameters p = parameters != nullptr ? parameters[i] : options.drive;
    if (p.brake_holding_torque == 0.0) p.brake_holding_torque = joints[i].torque_limit();
    if (!drives_[static_cast<std::size_t>(i)].configure(joints[i], p, buses[joints[i].bus])) {
      error_ = "a drive refused its channel";
      return false;
    }
  }
  error_ = "";
  return true;
}

void DriveEmulator::power_on() {
  double q[K] = {}, qd[K] = {};
  plant_->state(q, qd);
  const TimeNs t = now();
  for (int i = 0; i < joint_count_; ++i) drives_[static_cast<std::size_t>(i)].power_on(t, q[i]);
  sync_seen_.fill(false);
}

bool DriveEmulator::schedule_fault(const FaultSpec& f) {
  if (scheduled_count_ >= kMaxScheduledFaults || f.joint < 0 || f.joint >= joint_count_) return false;
  scheduled_[static_cast<std::size_t>(scheduled_count_++)] = Scheduled{f, false, false};
  apply_scheduled_faults();  // those due now
  return true;
}

void DriveEmulator::apply_scheduled_faults() {
  const TimeNs t = now();
  for (int s = 0; s < scheduled_count_; ++s) {
    Scheduled& x = scheduled_[static_cast<std::size_t>(s)];
    EmulatedDrive& d = drives_[static_cast<std::size_t>(x.spec.joint)];
    if (!x.started && counters_.cycles >= x.spec.start_cycle) {
      x.started = true;
      switch (x.spec.kind) {
        case FaultSpec::Kind::fault: d.inject_fault(static_cast<std::uint16_t>(x.spec.value), t); break;
        case FaultSpec::Kind::silence: d.set_silent(true); break;
        case FaultSpec::Kind::bus_off: d.set_bus_off(true, t); break;
        case FaultSpec::Kind::drop: d.set_tpdo_drop(x.spec.value, x.spec.seed); break;
        case FaultSpec::Kind::delay: d.set_tpdo_delay(static_cast<int>(x.spec.value)); break;
        case FaultSpec::Kind::bad_dlc: d.set_tpdo_wrong_dlc(true); break;
        case FaultSpec::Kind::unknown_cob: d.set_unknown_cob_id(true); break;
        case FaultSpec::Kind::mode_refused: d.set_mode_refused(true); break;
      }
    }
    if (x.started && !x.ended && x.spec.end_cycle > 0 && counters_.cycles >= x.spec.end_cycle) {
      x.ended = true;
      switch (x.spec.kind) {
        case FaultSpec::Kind::fault: break;  // cleared by a fault reset
        case FaultSpec::Kind::silence: d.set_silent(false); break;
        case FaultSpec::Kind::bus_off: d.set_bus_off(false, t); break;
        case FaultSpec::Kind::drop: d.set_tpdo_drop(0.0, x.spec.seed); break;
        case FaultSpec::Kind::delay: d.set_tpdo_delay(0); break;
        case FaultSpec::Kind::bad_dlc: d.set_tpdo_wrong_dlc(false); break;
        case FaultSpec::Kind::unknown_cob: d.set_unknown_cob_id(false); break;
        case FaultSpec::Kind::mode_refused: d.set_mode_refused(false); break;
      }
    }
  }
}

// ---- The bus side -------------------------------------------------------

void DriveEmulator::poll_drives(TimeNs t) {
  for (int i = 0; i < joint_count_; ++i) {
    EmulatedDrive& d = drives_[static_cast<std::size_t>(i)];
    if (t >= d.next_deadline()) d.poll(t);
  }
}

TimeNs DriveEmulator::next_deadline() const {
  TimeNs t = kNever;
  for (int i = 0; i < joint_count_; ++i) {
    const TimeNs d = drives_[static_cast<std::size_t>(i)].next_deadline();
    t = d < t ? d : t;
  }
  return t;
}

bool DriveEmulator::service(TimeNs deadline) {
  for (;;) {
    TimeNs t = now();
    poll_drives(t);
    bool any = false;
    for (int b = 0; b < bus_count_; ++b) {
      CanFrame f;
      CanResult r;
      while ((r = buses_[static_cast<std::size_t>(b)]->receive(f, t)) == CanResult::ok) {
        dispatch(b, f);
        any = true;
      }
      if (r == CanResult::bus_off || r == CanResult::error) ++counters_.rx_errors;
    }
    if (any) continue;  // timers may be due now, and more may have come
    t = now();
    if (t >= deadline) return true;
    TimeNs wake = next_deadline();
    wake = wake < deadline ? wake : deadline;
    if (wake <= t) wake = t + hal::kNsPerUs;
    const int b = wait_bus_;
    wait_bus_ = (wait_bus_ + 1) % bus_count_;
    const TimeNs until = bus_count_ == 1 ? wake : (wake < t + options_.poll_slice ? wake : t + options_.poll_slice);
    CanFrame f;
    const CanResult r = buses_[static_cast<std::size_t>(b)]->receive(f, until);
    if (r == CanResult::ok) {
      dispatch(b, f);
      continue;
    }
    if (r != CanResult::timeout) ++counters_.rx_errors;
    if (now() < until) return false;  // the interface did not wait: nothing more to do now
  }
}

void DriveEmulator::dispatch(int bus, const CanFrame& f) {
  std::uint8_t counter = 0;
  if (f.id == static_cast<std::uint32_t>(co::Function::sync)) {
    if (co::decode_sync(f, counter)) {
      ++counters_.syncs;
      on_sync(bus);
    } else {
      ++counters_.rx_unknown;
    }
    return;
  }
  const TimeNs t = now();
  bool taken = false;
  for (int i = 0; i < joint_count_; ++i) {
    EmulatedDrive& d = drives_[static_cast<std::size_t>(i)];
    if (d.channel().bus == bus && d.handle_frame(f, t)) taken = true;
  }
  if (f.id == static_cast<std::uint32_t>(co::Function::nmt)) {
    ++counters_.rx_nmt;
  } else if (!taken) {
    ++counters_.rx_unknown;
  } else if (co::node_of(co::Function::sdo_rx, f.id) != 0) {
    ++counters_.rx_sdo;
  } else if (co::node_of(co::Function::heartbeat, f.id) != 0) {
    ++counters_.rx_heartbeat;
  } else {
    ++counters_.rx_rpdo;
  }
}

void DriveEmulator::on_sync(int bus) {
  const std::size_t b = static_cast<std::size_t>(bus);
  if (sync_seen_[b]) {
    // This bus is a cycle ahead of another (a bus lost its SYNC, or the
    // firmware skipped it): run the pending cycle so the plant keeps going.
    ++counters_.incomplete_cycles;
    run_cycle();
  }
  sync_seen_[b] = true;
  for (int i = 0; i < bus_count_; ++i)
    if (!sync_seen_[static_cast<std::size_t>(i)]) return;
  run_cycle();
}

// ---- The lock-step cycle ------------------------------------------------

bool DriveEmulator::prescribed_torques(const double* q, const double* qd, const JointActuation* act, double* tau,
                                       bool* saturated) const {
  // The brakes and the quick-stop velocity loops prescribe their joints'
  // accelerations a_P; the others (F) have their torque. From M qdd + h = tau:
  //   qdd_F = M_FF^-1 (tau_F - h_F - M_FP a_P),   tau_P = M_PP a_P + M_PF qdd_F + h_P.
  const int n = joint_count_;
  double mm[K * K] = {}, h[K] = {};
  plant_->dynamics(mm, h);
  const double T = options_.period;
  double a[K] = {};
  bool prescribed[K] = {};
  int free_idx[K], nf = 0;
  for (int i = 0; i < n; ++i) {
    const JointActuation& x = act[i];
    prescribed[i] = x.kind != Actuation::torque;
    if (!prescribed[i]) {
      free_idx[nf++] = i;
    } else if (x.kind == Actuation::velocity_loop && x.deceleration > 0.0) {
      const double want = -qd[i] / T;  // to standstill within the period, if the ramp allows
      a[i] = want > x.deceleration ? x.deceleration : (want < -x.deceleration ? -x.deceleration : want);
    } else {  // hold: deadbeat on the velocity, half the position error per period
      a[i] = -qd[i] / T - kBrakePositionGain * (q[i] - x.hold_position) / (T * T);
    }
  }
  // A prescribed joint whose torque saturates cannot follow: it joins F with
  // its limit torque and the others are solved again (at most n passes).
  for (int pass = 0; pass <= n; ++pass) {
    double mff[K * K] = {}, x[K] = {};
    for (int r = 0; r < nf; ++r) {
      const int i = free_idx[r];
      double s = tau[i] - h[i];
      for (int j = 0; j < n; ++j)
        if (prescribed[j]) s -= mm[i * n + j] * a[j];
      x[r] = s;
      for (int c = 0; c < nf; ++c) mff[r * K + c] = mm[i * n + free_idx[c]];
    }
    if (nf > 0 && !cholesky_solve(mff, nf, x)) return false;
    double qdd[K] = {};
    for (int i = 0; i < n; ++i) qdd[i] = a[i];
    for (int r = 0; r < nf; ++r) qdd[free_idx[r]] = x[r];
    bool again = false;
    for (int i = 0; i < n; ++i) {
      if (!prescribed[i]) continue;
      double s = h[i];
      for (int j = 0; j < n; ++j) s += mm[i * n + j] * qdd[j];
      const double lim = act[i].torque_limit;
      tau[i] = s;
      if (s > lim || s < -lim) {
        tau[i] = s > lim ? lim : -lim;
        saturated[i] = true;
        prescribed[i] = false;
        free_idx[nf++] = i;
        again = true;
      }
    }
    if (!again) break;
  }
  return true;
}

void DriveEmulator::run_cycle() {
  sync_seen_.fill(false);
  apply_scheduled_faults();
  const TimeNs t = now();
  const int n = joint_count_;
  for (int i = 0; i < n; ++i) drives_[static_cast<std::size_t>(i)].latch_rpdo();
  double q[K] = {}, qd[K] = {}, tau[K] = {}, motor[K] = {};
  bool limited[K] = {}, slipped[K] = {}, saturated[K] = {};
  JointActuation act[K] = {};
  plant_->state(q, qd);
  bool live = false, moving = false, prescribed = false;
  for (int i = 0; i < n; ++i) {
    live = live || drives_[static_cast<std::size_t>(i)].live();
    moving = moving || std::abs(qd[i]) > kRestVelocity;
  }
  // No live drive: every brake holds and plant time stands still, once the
  // brakes have brought the joints to rest (a brake that engaged on a moving
  // joint, after a fault or disable voltage, stops it first, slipping at its
  // holding torque).
  if (live || moving) {
    for (int i = 0; i < n; ++i) {
      act[i] = drives_[static_cast<std::size_t>(i)].actuation();
      if (act[i].kind == Actuation::torque) {
        // rpdo_delay 1: the torque of the RPDO before, as a drive that actuates at the next SYNC.
        tau[i] = options_.rpdo_delay ? delayed_torque_[static_cast<std::size_t>(i)] : act[i].torque;
        limited[i] = act[i].limited;
      } else {
        prescribed = true;
      }
      delayed_torque_[static_cast<std::size_t>(i)] = act[i].kind == Actuation::torque ? act[i].torque : 0.0;
    }
    if (prescribed && !prescribed_torques(q, qd, act, tau, saturated)) {
      // M not positive definite: cannot happen for a physical plant; hold nothing.
      for (int i = 0; i < n; ++i)
        if (act[i].kind != Actuation::torque) tau[i] = 0.0;
    }
    for (int i = 0; i < n; ++i) {
      if (act[i].kind == Actuation::brake) {
        slipped[i] = saturated[i];
      } else {
        motor[i] = tau[i];
        if (act[i].kind == Actuation::velocity_loop) limited[i] = saturated[i];
      }
    }
    plant_->step(tau);
    ++counters_.plant_steps;
    plant_->state(q, qd);
  } else {
    delayed_torque_.fill(0.0);
  }
  for (int i = 0; i < n; ++i)
    drives_[static_cast<std::size_t>(i)].complete_cycle(t, q[i], qd[i], motor[i], limited[i], slipped[i]);
  ++counters_.cycles;
}

EmulatorCounters DriveEmulator::counters() const {
  EmulatorCounters c = counters_;
  for (int i = 0; i < joint_count_; ++i) {
    const DriveCounters& d = drives_[static_cast<std::size_t>(i)].counters();
    c.tx_tpdo += d.tx_tpdo;
    c.tx_sdo += d.tx_sdo;
    c.tx_heartbeat += d.tx_heartbeat;
    c.tx_emcy += d.tx_emcy;
    c.tx_malformed += d.tx_malformed;
    c.tx_suppressed += d.tx_suppressed;
    c.tx_dropped += d.tx_dropped;
    c.tx_failed += d.tx_failed;
    c.rpdo_length_errors += d.rpdo_length_errors;
    c.sdo_aborts += d.sdo_aborts;
    c.faults_injected += d.faults_injected;
    c.heartbeat_timeouts += d.heartbeat_timeouts;
    c.rpdo_timeouts += d.rpdo_timeouts;
    c.quick_stops += d.quick_stops;
    c.faults += d.faults;
  }
  return c;
}

}  // namespace osftde::sim
