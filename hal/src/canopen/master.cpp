#include "osftde/hal/canopen/master.hpp"

#include <cmath>
#include <cstdio>

#include "osftde/hal/canopen/bus_load.hpp"
#include "osftde/hal/canopen/objects.hpp"

namespace osftde::hal::canopen {

const char* to_string(MasterError e) {
  switch (e) {
    case MasterError::none: return "none";
    case MasterError::invalid_config: return "invalid_config";
    case MasterError::bus_overload: return "bus_overload";
    case MasterError::no_boot_up: return "no_boot_up";
    case MasterError::sdo_timeout: return "sdo_timeout";
    case MasterError::sdo_abort: return "sdo_abort";
    case MasterError::wrong_device: return "wrong_device";
    case MasterError::mismatch: return "mismatch";
    case MasterError::no_tpdo: return "no_tpdo";
    case MasterError::send_failed: return "send_failed";
  }
  return "?";
}

const char* to_string(StepCheck c) {
  switch (c) {
    case StepCheck::none: return "none";
    case StepCheck::equal: return "equal";
    case StepCheck::all_bits_set: return "all_bits_set";
    case StepCheck::rated_torque: return "rated_torque";
    case StepCheck::encoder: return "encoder";
    case StepCheck::joint_max_torque: return "joint_max_torque";
    case StepCheck::plus_node_id: return "plus_node_id";
    case StepCheck::mode_display: return "mode_display";
    case StepCheck::device_name: return "device_name";
  }
  return "?";
}

namespace {
bool in_fault(cia402::State s) { return s == cia402::State::fault || s == cia402::State::fault_reaction_active; }

// 0x60C2: period = value * 10^index s, value 1..255, index -3..-6.
bool interpolation_period(TimeNs period, std::uint8_t& value, std::int8_t& index) {
  TimeNs unit = kNsPerMs;
  for (std::int8_t e = -3; e >= -6; --e, unit /= 10) {
    if (period % unit == 0 && period / unit <= 255 && period / unit >= 1) {
      value = static_cast<std::uint8_t>(period / unit);
      index = e;
      return true;
    }
  }
  return false;
}
}  // namespace

CanOpenMaster::CanOpenMaster(CanIface* const* ifaces, const MasterConfig& config) : config_(config) {
  tpdo1_ = config_.lean_tpdo1 ? kTpdo1Lean : kTpdo1Full;
  if (config_.buses < 1 || config_.buses > kMaxBuses || config_.drives < 1 || config_.drives > kMaxDrives) {
    fail(MasterError::invalid_config, -1, "drive or bus count out of range");
    return;
  }
  for (int b = 0; b < config_.buses; ++b) {
    ifaces_[static_cast<std::size_t>(b)] = ifaces[b];
    if (ifaces[b] == nullptr) {
      fail(MasterError::invalid_config, -1, "a bus of the group has no interface");
      return;
    }
  }
  int bad = -1;
  const JointMapError je = validate_map(config_.channel.data(), config_.drives, config_.buses, bad);
  if (je != JointMapError::ok) {
    std::snprintf(error_text_, sizeof error_text_, "joint map, joint %d: %s", bad, to_string(je));
    error_ = MasterError::invalid_config;
    phase_ = Phase::failed;
    return;
  }
  std::uint8_t value = 0;
  std::int8_t index = 0;
  if (!interpolation_period(config_.period, value, index)) {
    fail(MasterError::invalid_config, -1, "control period not expressible as 0x60C2 (1..255 x 10^-3..-6 s)");
    return;
  }
  // Worst-case bus load per bus: refuse what does not fit, say by how much.
  for (int b = 0; b < config_.buses; ++b) {
    BusLoadInput in;
    for (int d = 0; d < config_.drives; ++d) in.nodes += config_.channel[static_cast<std::size_t>(d)].bus == b;
    in.tpdo_bytes[0] = tpdo1_.bytes();
    in.bitrate = config_.bitrate;
    in.period = static_cast<double>(config_.period) * 1e-9;
    in.heartbeat_period = config_.drive_heartbeat_ms * 1e-3;
    const BusLoad load = bus_load(in);
    utilisation_[static_cast<std::size_t>(b)] = load.utilisation;
    if (!load.fits()) {
      std::snprintf(error_text_, sizeof error_text_,
                    "bus %d: %d drives need %d bits per cycle worst case (%.1f %% of %.0f bits per period, %.1f %% "
                    "over); it allows %.0f Hz",
                    b, in.nodes, load.bits_per_cycle, 100.0 * load.utilisation, in.bitrate * in.period,
                    100.0 * (load.utilisation - 1.0), load.max_rate_hz);
      error_ = MasterError::bus_overload;
      phase_ = Phase::failed;
      return;
    }
  }
  // Receive exactly what the master consumes from each drive.
  for (int b = 0; b < config_.buses; ++b) {
    std::array<CanFilter, CanIface::kMaxFilters> filters{};
    std::size_t n = 0;
    for (int d = 0; d < config_.drives && n + 5 <= filters.size(); ++d) {
      const JointChannel& c = config_.channel[static_cast<std::size_t>(d)];
      if (c.bus != b) continue;
      for (Function f : {Function::tpdo1, Function::tpdo2, Function::heartbeat, Function::emcy, Function::sdo_tx})
        filters[n++] = {cob_id(f, c.node), 0x7FF};
    }
    ifaces_[static_cast<std::size_t>(b)]->set_filters(filters.data(), n);
  }
  build_steps();
}

void CanOpenMaster::fail(MasterError e, int drive, const char* what, std::uint32_t code) {
  if (error_ != MasterError::none) return;
  error_ = e;
  phase_ = Phase::failed;
  if (drive < 0) {
    std::snprintf(error_text_, sizeof error_text_, "%s", what);
  } else {
    const JointChannel& c = config_.channel[static_cast<std::size_t>(drive)];
    if (e == MasterError::sdo_abort) {
      std::snprintf(error_text_, sizeof error_text_, "drive %d (bus %d, node %d): %s: abort 0x%08X %s", drive, c.bus,
                    c.node, what, static_cast<unsigned>(code), sdo_abort_text(code));
    } else {
      std::snprintf(error_text_, sizeof error_text_, "drive %d (bus %d, node %d): %s", drive, c.bus, c.node, what);
    }
  }
}

void CanOpenMaster::build_steps() {
  // The same list for every drive; node-relative COB-IDs are added when the step is issued.
  std::uint8_t ip_value = 1;
  std::int8_t ip_index = -3;
  interpolation_period(config_.period, ip_value, ip_index);
  int n = 0;
  auto add = [&](bool w, std::uint16_t index, std::uint8_t sub, std::uint8_t size, std::uint32_t value,
                 StepCheck check = StepCheck::none) {
    steps_[static_cast<std::size_t>(n++)] = {w, index, sub, size, value, check};
  };
  add(false, od::device_type, 0, 4, kDeviceTypeServoDrive, StepCheck::equal);
  add(false, od::device_name, 0, 0, 0, StepCheck::device_name);  // for the diagnostics; optional
  add(false, od::supported_drive_modes, 0, 4, kSupportsCst, StepCheck::all_bits_set);
  add(false, od::rated_torque, 0, 4, 0, StepCheck::rated_torque);
  add(false, od::encoder_increments, 1, 4, 0, StepCheck::encoder);
  add(true, od::max_torque, 0, 2, 0, StepCheck::joint_max_torque);
  add(true, od::modes_of_operation, 0, 1, static_cast<std::uint8_t>(kModeCyclicSynchronousTorque));
  add(true, od::interpolation_time_period, 1, 1, ip_value);
  add(true, od::interpolation_time_period, 2, 1, static_cast<std::uint8_t>(ip_index));
  add(true, od::abort_connection_option, 0, 2, static_cast<std::uint16_t>(config_.abort_connection));
  add(true, od::quick_stop_option, 0, 2, static_cast<std::uint16_t>(config_.quick_stop_option));
  add(true, od::producer_heartbeat_time, 0, 2, config_.drive_heartbeat_ms);
  add(true, od::consumer_heartbeat_time, 1, 4,
      static_cast<std::uint32_t>(config_.master_node) << 16 | config_.drive_consumer_ms);
  // PDOs by the CiA 301 procedure; the COB-ID is base + node (bit 31 in value kept).
  auto pdo = [&](std::uint16_t comm, std::uint16_t map, Function f, const PdoMapping& m, bool rpdo) {
    add(true, comm, 1, 4, kPdoCobIdInvalid | static_cast<std::uint32_t>(f), StepCheck::plus_node_id);
    add(true, comm, 2, 1, kPdoSynchronous);
    add(true, map, 0, 1, 0);
    for (int i = 0; i < m.count; ++i)
      add(true, map, static_cast<std::uint8_t>(i + 1), 4, m.entries[static_cast<std::size_t>(i)]);
    add(true, map, 0, 1, m.count);
    if (rpdo) add(true, comm, 5, 2, config_.rpdo_timeout_ms);
    add(true, comm, 1, 4, static_cast<std::uint32_t>(f), StepCheck::plus_node_id);
  };
  pdo(od::rpdo_communication, od::rpdo_mapping, Function::rpdo1, kRpdo1, true);
  pdo(od::tpdo_communication, od::tpdo_mapping, Function::tpdo1, tpdo1_, false);
  pdo(od::tpdo_communication + 1, od::tpdo_mapping + 1, Function::tpdo2, kTpdo2, false);
  // After NMT start and the drive's first SYNC cycle (a drive may switch
  // modes only there): the mode it runs, 0x6061, must be the one written.
  start_step_ = n;
  add(false, od::modes_of_operation_display, 0, 1, static_cast<std::uint8_t>(kModeCyclicSynchronousTorque),
      StepCheck::mode_display);
  step_count_ = n;
}

int CanOpenMaster::drive_of(int bus, std::uint8_t node) const {
  for (int d = 0; d < config_.drives; ++d) {
    const JointChannel& c = config_.channel[static_cast<std::size_t>(d)];
    if (c.bus == bus && c.node == node) return d;
  }
  return -1;
}

bool CanOpenMaster::send(int bus, const CanFrame& f, TimeNs deadline) {
  const CanResult r = ifaces_[static_cast<std::size_t>(bus)]->send(f, deadline);
  if (r == CanResult::ok) return true;
  ++stats_.tx_failures;
  if (r == CanResult::bus_off) bus_off_ = true;
  return false;
}

void CanOpenMaster::issue_sdo(int d, TimeNs now) {
  const auto i = static_cast<std::size_t>(d);
  const JointChannel& c = config_.channel[i];
  SdoStep s = steps_[static_cast<std::size_t>(step_[i])];
  if (s.check == StepCheck::joint_max_torque) s.value = c.max_torque_per_mille;
  if (s.check == StepCheck::plus_node_id) s.value += c.node;
  SdoClient& client = sdo_[i];
  std::uint8_t* value = sdo_value_[i].data();
  CanFrame f;
  if (s.write) {
    for (std::size_t k = 0; k < 4; ++k) value[k] = static_cast<std::uint8_t>(s.value >> (8 * k));
    f = client.start_download(c.node, s.index, s.sub, value, s.size);
  } else if (s.check == StepCheck::device_name) {
    DriveView& v = views_[i];
    for (char& ch : v.device_name) ch = '\0';
    f = client.start_upload(c.node, s.index, s.sub, reinterpret_cast<std::uint8_t*>(v.device_name), kSdoMaxTransfer,
                            /*truncate=*/true);
  } else {
    f = client.start_upload(c.node, s.index, s.sub, value, 4);
  }
  if (!send(c.bus, f, now + config_.sdo_timeout)) {
    fail(MasterError::send_failed, d, "SDO request not sent");
    return;
  }
  sdo_pending_[i] = true;
  sdo_deadline_[i] = now + config_.sdo_timeout;
}

BringUp CanOpenMaster::bring_up(TimeNs) {
  const TimeNs t = now();
  switch (phase_) {
    case Phase::failed: return BringUp::failed;
    case Phase::done: return BringUp::done;
    case Phase::idle:
      for (int b = 0; b < config_.buses; ++b) send(b, encode_nmt({NmtCommand::reset_communication, 0}), t + config_.period);
      phase_ = Phase::booting;
      phase_deadline_ = t + config_.boot_timeout;
      return BringUp::in_progress;
    default: break;
  }
  // Wait up to one period for answers, then take whatever else is queued.
  for (int b = 0; b < config_.buses; ++b) drain(t + config_.period / config_.buses, b, false);
  const TimeNs t1 = now();
  if (phase_ == Phase::booting) {
    bool all = true;
    for (int d = 0; d < config_.drives; ++d) all = all && views_[static_cast<std::size_t>(d)].booted;
    if (all) {
      phase_ = Phase::configuring;
      for (int d = 0; d < config_.drives && phase_ != Phase::failed; ++d) issue_sdo(d, t1);
    } else if (t1 > phase_deadline_) {
      for (int d = 0; d < config_.drives; ++d)
        if (!views_[static_cast<std::size_t>(d)].booted) {
          fail(MasterError::no_boot_up, d, "no boot-up message after NMT reset communication");
          break;
        }
    }
  }
  if (phase_ == Phase::configuring || phase_ == Phase::starting) {
    const bool starting = phase_ == Phase::starting;
    const int last = starting ? step_count_ : start_step_;
    bool all = true;
    for (int d = 0; d < config_.drives; ++d) {
      const auto i = static_cast<std::size_t>(d);
      if (step_[i] >= last) continue;
      all = false;
      // Started: the checks after the drive's first TPDO (its first SYNC cycle in operational).
      if (starting && !sdo_pending_[i] && started_[i]) issue_sdo(d, t1);
      if (sdo_pending_[i] && t1 > sdo_deadline_[i]) {
        // CiA 301: the client ends a transfer it gives up on with an abort
        // (0x05040000 SDO protocol timed out), so the server closes it too.
        const JointChannel& c = config_.channel[i];
        send(c.bus, sdo_[i].abort(sdo_abort::timeout), t1 + config_.period);
        char what[64];
        std::snprintf(what, sizeof what, "no SDO answer for 0x%04X:%02X",
                      steps_[static_cast<std::size_t>(step_[i])].index, steps_[static_cast<std::size_t>(step_[i])].sub);
        fail(MasterError::sdo_timeout, d, what);
      } else if (starting && !started_[i] && t1 > phase_deadline_) {
        fail(MasterError::no_tpdo, d, "no TPDO after NMT start and SYNC");
      }
    }
    if (all && phase_ == Phase::configuring) {
      for (int d = 0; d < config_.drives; ++d) {
        const JointChannel& c = config_.channel[static_cast<std::size_t>(d)];
        send(c.bus, encode_nmt({NmtCommand::start, c.node}), t1 + config_.period);
      }
      phase_ = Phase::starting;
      phase_deadline_ = t1 + config_.sdo_timeout;
    } else if (all && phase_ == Phase::starting) {
      for (int d = 0; d < config_.drives; ++d) views_[static_cast<std::size_t>(d)].configured = true;
      phase_ = Phase::done;
    }
  }
  if (phase_ == Phase::failed) return BringUp::failed;
  return phase_ == Phase::done ? BringUp::done : BringUp::in_progress;
}

void CanOpenMaster::drain(TimeNs deadline, int bus, bool until_complete) {
  CanIface& iface = *ifaces_[static_cast<std::size_t>(bus)];
  CanFrame f;
  bool first = true;
  for (;;) {
    // A drive whose heartbeat is lost is not waited for: its samples are
    // missing this cycle either way, and waiting the whole deadline every
    // cycle for it would stretch the stop that follows.
    if (until_complete && bus_complete(bus, true)) return;
    // Only the first receive waits (or every one, while the cycle's frames are incomplete).
    const TimeNs d = (first || until_complete) ? deadline : iface.now();
    const CanResult r = iface.receive(f, d);
    first = false;
    if (r == CanResult::bus_off) bus_off_ = true;
    if (r != CanResult::ok) return;
    dispatch(f, bus);
  }
}

void CanOpenMaster::dispatch(const CanFrame& f, int bus) {
  std::uint8_t node = 0;
  if ((node = node_of(Function::tpdo1, f.id)) != 0 || (node = node_of(Function::tpdo2, f.id)) != 0) {
    on_tpdo(f, bus, node);
    return;
  }
  Heartbeat hb;
  if (decode_heartbeat(f, hb)) {
    on_heartbeat(hb, bus);
    return;
  }
  Emergency e;
  if (decode_emcy(f, e)) {
    on_emcy(e, bus);
    return;
  }
  SdoMessage m;
  SdoSegmented g;
  if (decode_sdo(f, true, m, node) || decode_sdo_segmented(f, true, g, node)) {
    on_sdo_response(f, bus, node);
    return;
  }
  count_undecoded(f);
}

// TPDO1 (statusword, position, torque actual) or TPDO2 (velocity) of this cycle.
void CanOpenMaster::on_tpdo(const CanFrame& f, int bus, std::uint8_t node) {
  const int d = drive_of(bus, node);
  if (d < 0) {
    ++stats_.unexpected_frames;
    return;
  }
  const auto i = static_cast<std::size_t>(d);
  DriveView& v = views_[i];
  std::uint32_t values[8] = {};
  const bool first_pdo = f.id == cob_id(Function::tpdo1, node);
  if (!unpack_pdo(first_pdo ? tpdo1_ : kTpdo2, f, values)) {
    ++stats_.malformed_frames;
    return;
  }
  if (phase_ == Phase::starting && first_pdo) started_[i] = true;
  if (first_pdo) {
    const bool was_fault = in_fault(v.state);
    v.statusword = static_cast<std::uint16_t>(values[0]);
    v.state = cia402::decode_statusword(v.statusword);
    if (!was_fault && in_fault(v.state)) {
      // Entering fault: its cause is the newest error EMCY no error reset followed, or the next one.
      faulted_[i] = true;
      cause_pending_[i] = !error_active_[i];
      v.fault_cause = error_active_[i] ? last_error_[i] : EmcyRecord{};
    } else if (was_fault && !in_fault(v.state)) {
      cause_pending_[i] = false;  // the fault is over; fault_cause keeps what caused it
    }
    v.position = as_signed(values[1], 32);
    if (tpdo1_.count > 2) v.torque_actual = static_cast<std::int16_t>(as_signed(values[2], 16));
    fresh_[i] |= 1;
    stamp_[i] = f.stamp ? f.stamp : now();
  } else {
    v.velocity = as_signed(values[0], 32);
    fresh_[i] |= 2;
  }
}

// NMT error control: a drive's heartbeat, or its boot-up message.
void CanOpenMaster::on_heartbeat(const Heartbeat& hb, int bus) {
  const int d = drive_of(bus, hb.node);
  if (d < 0) {
    ++stats_.unexpected_frames;
    return;
  }
  DriveView& v = views_[static_cast<std::size_t>(d)];
  v.nmt = hb.state;
  v.last_heartbeat = now();
  if (hb.state == NmtState::boot_up) {
    // A drive that boots again once it was being configured has lost what
    // it was told: during bring-up that fails it, after it the drive stays
    // lost (its later heartbeats do not make it good again).
    if (v.booted && (phase_ == Phase::configuring || phase_ == Phase::starting)) {
      fail(MasterError::no_boot_up, d, "booted again during configuration (its settings are lost)");
      return;
    }
    v.booted = true;
    if (phase_ == Phase::done) v.rebooted = true;
  }
  v.heartbeat_lost = v.rebooted;
}

// EMCY: into the drive's history. An error reset (0x0000) is kept there but
// does not overwrite last_emcy or a fault's cause.
void CanOpenMaster::on_emcy(const Emergency& e, int bus) {
  const int d = drive_of(bus, e.node);
  ++stats_.emergencies;
  if (d < 0) return;
  const auto i = static_cast<std::size_t>(d);
  DriveView& v = views_[i];
  const EmcyRecord r{e.error_code, e.error_register, now()};
  v.emcy_ring[v.emcy_count % kEmcyHistory] = r;
  ++v.emcy_count;
  if (e.error_code == emcy_code::no_error) {
    error_active_[i] = false;
    return;
  }
  v.last_emcy = e.error_code;
  last_error_[i] = r;
  error_active_[i] = true;
  if (cause_pending_[i] && in_fault(v.state)) {
    v.fault_cause = r;
    cause_pending_[i] = false;
  }
}

int CanOpenMaster::drive_report(int i, char* out, std::size_t size) const {
  const DriveView& v = views_[static_cast<std::size_t>(i)];
  const JointChannel& c = config_.channel[static_cast<std::size_t>(i)];
  char cause[96] = "";
  if (v.fault_cause.code != 0)
    std::snprintf(cause, sizeof cause, ", fault caused by 0x%04X %s (error register 0x%02X)",
                  static_cast<unsigned>(v.fault_cause.code), emcy_code_name(v.fault_cause.code),
                  static_cast<unsigned>(v.fault_cause.error_register));
  char history[32 + 16 * kEmcyHistory] = "";
  std::size_t h = 0;
  EmcyRecord r;
  for (int k = 0; v.emcy(k, r) && h < sizeof history; ++k) {
    const int w = std::snprintf(history + h, sizeof history - h, "%s0x%04X/0x%02X", k == 0 ? "; newest first: " : ", ",
                                static_cast<unsigned>(r.code), static_cast<unsigned>(r.error_register));
    if (w < 0) break;
    h += static_cast<std::size_t>(w);
  }
  return std::snprintf(out, size, "drive %d (bus %d, node %d, \"%s\"): NMT %s, CiA 402 %s, EMCY %u%s%s%s", i, c.bus,
                       c.node, v.device_name, to_string(v.nmt), cia402::to_string(v.state),
                       static_cast<unsigned>(v.emcy_count), cause, history, v.heartbeat_lost ? ", heartbeat lost" : "");
}

int CanOpenMaster::fault_report(int i, char* out, std::size_t size) const {
  const auto d = static_cast<std::size_t>(i);
  const DriveView& v = views_[d];
  if (!faulted_[d] && !in_fault(v.state)) return 0;
  const JointChannel& c = config_.channel[d];
  if (v.fault_cause.code == 0)
    return std::snprintf(out, size, "drive %d (bus %d, node %d, \"%s\"): %s, cause not reported (no EMCY)", i, c.bus,
                         c.node, v.device_name, cia402::to_string(v.state));
  return std::snprintf(out, size, "drive %d (bus %d, node %d, \"%s\"): %s, caused by EMCY 0x%04X %s (error register 0x%02X)",
                       i, c.bus, c.node, v.device_name, cia402::to_string(v.state),
                       static_cast<unsigned>(v.fault_cause.code), emcy_code_name(v.fault_cause.code),
                       static_cast<unsigned>(v.fault_cause.error_register));
}

// An answer on the drive's SDO channel, for its pending bring-up step: the
// next request of the transfer, or its end (checked, then the next step).
void CanOpenMaster::on_sdo_response(const CanFrame& f, int bus, std::uint8_t node) {
  const int d = drive_of(bus, node);
  if (d < 0 || (phase_ != Phase::configuring && phase_ != Phase::starting)) {
    ++stats_.unexpected_frames;
    return;
  }
  const auto i = static_cast<std::size_t>(d);
  if (!sdo_pending_[i]) {
    ++stats_.unexpected_frames;
    return;
  }
  const SdoStep& s = steps_[static_cast<std::size_t>(step_[i])];
  const JointChannel& c = config_.channel[i];
  SdoClient& client = sdo_[i];
  CanFrame reply;
  char what[96];
  std::snprintf(what, sizeof what, "%s 0x%04X:%02X", s.write ? "write" : "read", s.index, s.sub);
  switch (client.on_frame(f, reply)) {
    case SdoClient::Event::ignored:  // another object's answer
      ++stats_.unexpected_frames;
      return;
    case SdoClient::Event::malformed:
      ++stats_.malformed_frames;
      return;
    case SdoClient::Event::send:  // the next segment (request): the timeout starts again
      if (!send(c.bus, reply, now() + config_.sdo_timeout)) {
        fail(MasterError::send_failed, d, "SDO request not sent");
        return;
      }
      sdo_deadline_[i] = now() + config_.sdo_timeout;
      return;
    case SdoClient::Event::server_abort:
      if (s.check == StepCheck::device_name) {  // no 0x1008: optional
        views_[i].device_name[0] = '\0';
        step_done(d);
        return;
      }
      fail(MasterError::sdo_abort, d, what, client.abort_code());
      return;
    case SdoClient::Event::client_abort:  // the drive broke the protocol (toggle bit, size): the abort goes out
      send(c.bus, reply, now() + config_.period);
      std::snprintf(what, sizeof what, "%s 0x%04X:%02X, aborted by the master", s.write ? "write" : "read", s.index,
                    s.sub);
      fail(MasterError::sdo_abort, d, what, client.abort_code());
      return;
    case SdoClient::Event::done:
      break;
  }
  if (s.check == StepCheck::device_name) {
    views_[i].device_name[client.stored()] = '\0';  // a name longer than the buffer is cut
  } else if (!s.write) {
    if (!check_read(d, s, client.value(), client.segmented() ? client.received() : client.size_indicated())) return;
  }
  step_done(d);
}

void CanOpenMaster::step_done(int d) {
  const auto i = static_cast<std::size_t>(d);
  sdo_pending_[i] = false;
  // The next step at once, up to NMT start; the later ones wait for the drive's first TPDO.
  ++step_[i];
  if (step_[i] < step_count_ && (step_[i] < start_step_ || started_[i])) issue_sdo(d, now());
}

bool CanOpenMaster::check_read(int d, const SdoStep& s, std::uint32_t value, std::size_t size) {
  const JointChannel& c = config_.channel[static_cast<std::size_t>(d)];
  bool ok = true;
  std::uint32_t expected = s.value;
  switch (s.check) {
    case StepCheck::equal: ok = value == s.value; break;
    case StepCheck::all_bits_set: ok = (value & s.value) == s.value; break;
    case StepCheck::rated_torque:
      ok = value == (expected = static_cast<std::uint32_t>(std::lround(c.rated_torque * 1000.0)));
      break;
    case StepCheck::encoder: ok = value == (expected = c.counts_per_turn); break;
    case StepCheck::mode_display:  // INTEGER8: one byte, or no size indicated
      ok = (size == 0 || size == 1) && as_signed(value, 8) == static_cast<std::int8_t>(s.value);
      break;
    case StepCheck::none:
    case StepCheck::joint_max_torque:
    case StepCheck::plus_node_id:
    case StepCheck::device_name:
      break;
  }
  if (ok) return true;
  char what[96];
  if (s.check == StepCheck::mode_display) {
    std::snprintf(what, sizeof what, "0x%04X:%02X (mode display) is %d after NMT start, not %d (cyclic synchronous torque)",
                  s.index, s.sub, static_cast<int>(as_signed(value, 8)), static_cast<int>(s.value));
    fail(MasterError::mismatch, d, what);
    return false;
  }
  std::snprintf(what, sizeof what, "0x%04X:%02X is 0x%08X, the joint map needs 0x%08X", s.index, s.sub,
                static_cast<unsigned>(value), static_cast<unsigned>(expected));
  const bool identity = s.check == StepCheck::equal || s.check == StepCheck::all_bits_set;
  fail(identity ? MasterError::wrong_device : MasterError::mismatch, d, what);
  return false;
}

// Not a frame the master decodes: on one of its COB-IDs it is malformed, else unexpected.
void CanOpenMaster::count_undecoded(const CanFrame& f) {
  if (node_of(Function::tpdo1, f.id) || node_of(Function::heartbeat, f.id) || node_of(Function::emcy, f.id) ||
      node_of(Function::sdo_tx, f.id))
    ++stats_.malformed_frames;
  else
    ++stats_.unexpected_frames;
}

bool CanOpenMaster::bus_complete(int bus, bool skip_lost) const {
  for (int d = 0; d < config_.drives; ++d) {
    const auto i = static_cast<std::size_t>(d);
    if (config_.channel[i].bus != bus || fresh_[i] == need_) continue;
    if (!(skip_lost && views_[i].heartbeat_lost)) return false;
  }
  return true;
}

void CanOpenMaster::sync(TimeNs) {
  if (phase_ == Phase::starting) {
    // One SYNC for the drives' first cycle in operational, before the mode
    // display is read; again every 10 periods while a drive has not answered
    // it. Not one per tick: nothing waits for the TPDOs here, and drives
    // slower than the ticks would fall behind by a SYNC each tick.
    const TimeNs t = now();
    bool all = true;
    for (int d = 0; d < config_.drives; ++d) all = all && started_[static_cast<std::size_t>(d)];
    // Repeated no faster than a quarter of the SDO timeout: a drive's first
    // cycle in operational can take tens of ms, and every extra SYNC is a
    // cycle it would run and answer later.
    const TimeNs repeat = 10 * config_.period > config_.sdo_timeout / 4 ? 10 * config_.period : config_.sdo_timeout / 4;
    if (all || (start_syncs_ > 0 && t - last_start_sync_ < repeat)) return;
    for (int b = 0; b < config_.buses; ++b) send(b, encode_sync(), t + config_.period / 2);
    ++start_syncs_;
    last_start_sync_ = t;
    return;
  }
  if (phase_ != Phase::done) return;
  const TimeNs t = now();
  // Late frames of the last cycle first, so they are not taken for this one's.
  for (int b = 0; b < config_.buses; ++b) drain(t, b, false);
  fresh_.fill(0);
  for (int b = 0; b < config_.buses; ++b) send(b, encode_sync(), t + config_.period / 2);
  synced_ = true;
}

BusResult CanOpenMaster::collect(TimeNs deadline) {
  ++stats_.reads;
  // No SYNC this cycle (the tick in which bring-up finished): no TPDO will come.
  if (phase_ != Phase::done || !synced_) return BusResult::timeout;
  synced_ = false;
  bool complete = true;
  for (int b = 0; b < config_.buses; ++b) {
    drain(deadline, b, true);
    complete = complete && bus_complete(b, false);
  }
  if (bus_off_) return BusResult::fault;
  if (!complete) {
    ++stats_.timeouts;
    return BusResult::timeout;
  }
  return BusResult::ok;
}

BusResult CanOpenMaster::write(const double* torque) {
  ++stats_.writes;
  if (phase_ != Phase::done) return BusResult::ok;
  const TimeNs t = now();
  cia402::State wanted = cia402::State::switch_on_disabled;
  if (request_ == DriveRequest::enable) wanted = cia402::State::operation_enabled;
  if (request_ == DriveRequest::quick_stop) wanted = cia402::State::quick_stop_active;
  BusResult result = BusResult::ok;
  for (int d = 0; d < config_.drives; ++d) {
    const auto i = static_cast<std::size_t>(d);
    const JointChannel& c = config_.channel[i];
    const cia402::State s = views_[i].state;
    std::uint16_t controlword = 0;
    if (s == cia402::State::fault) {
      // Only an enable request resets a fault: a rising edge of bit 7 every other cycle.
      fault_reset_edge_[i] = request_ == DriveRequest::enable && !fault_reset_edge_[i];
      controlword = fault_reset_edge_[i] ? cia402::cw::cmd_fault_reset : 0;
    } else {
      controlword = cia402::next_controlword(s, wanted, false);
    }
    std::int16_t per_mille = 0;
    if (request_ == DriveRequest::enable && s == cia402::State::operation_enabled) {
      if (!std::isfinite(torque[d])) {
        ++stats_.rejected_commands;
        result = BusResult::rejected;
      } else {
        per_mille = torque_per_mille(c, torque[d]);
      }
    }
    const std::uint32_t values[2] = {controlword, static_cast<std::uint16_t>(per_mille)};
    if (!send(c.bus, pack_pdo(kRpdo1, cob_id(Function::rpdo1, c.node), values), t + config_.period / 2))
      result = bus_off_ ? BusResult::fault : BusResult::timeout;
  }
  return result;
}

void CanOpenMaster::poll(TimeNs) {
  // Once the drives run: every frame already received is read before the
  // consumer judges. After the master itself was late (its thread held off,
  // the cycle's TPDOs in and the drives' later heartbeats still queued behind
  // them), a heartbeat that came in time is waiting here, not lost. Nothing
  // waits. (During bring-up, bring_up() reads the bus every tick and owns
  // the failures its frames can cause.)
  if (phase_ == Phase::done)
    for (int b = 0; b < config_.buses; ++b) drain(now(), b, false);
  const TimeNs t = now();
  if (t - last_master_heartbeat_ >= config_.master_heartbeat_ms * kNsPerMs) {
    last_master_heartbeat_ = t;
    const NmtState s = phase_ == Phase::done ? NmtState::operational : NmtState::pre_operational;
    for (int b = 0; b < config_.buses; ++b) send(b, encode_heartbeat({config_.master_node, s}), t + config_.period);
  }
  for (int d = 0; d < config_.drives; ++d) {
    DriveView& v = views_[static_cast<std::size_t>(d)];
    if (v.booted && !v.heartbeat_lost && t - v.last_heartbeat > config_.heartbeat_timeout) {
      v.heartbeat_lost = true;
      ++stats_.heartbeat_timeouts;
    }
  }
  for (int b = 0; b < config_.buses; ++b)
    if (ifaces_[static_cast<std::size_t>(b)]->state() == CanBusState::bus_off) bus_off_ = true;
}

DriveSummary CanOpenMaster::drives() const {
  DriveSummary s;
  s.all_enabled = phase_ == Phase::done;
  s.all_stopped = true;
  for (int d = 0; d < config_.drives; ++d) {
    const DriveView& v = views_[static_cast<std::size_t>(d)];
    using cia402::State;
    s.all_enabled = s.all_enabled && v.state == State::operation_enabled;
    const bool holding = v.state == State::switch_on_disabled || v.state == State::ready_to_switch_on ||
                         v.state == State::switched_on || v.state == State::fault;
    s.all_stopped = s.all_stopped && holding;
    s.any_fault = s.any_fault || v.state == State::fault || v.state == State::fault_reaction_active;
    s.any_quick_stop = s.any_quick_stop || v.state == State::quick_stop_active;
    s.link_lost = s.link_lost || v.heartbeat_lost;
  }
  s.link_lost = s.link_lost || bus_off_;
  return s;
}

CanOpenMaster::ShutDown CanOpenMaster::shut_down(TimeNs deadline) {
  ShutDown r;
  request_ = DriveRequest::disable;
  const std::array<double, kMaxDrives> zero{};
  // Up to four attempts: each waits a quarter of the time for the TPDOs.
  const TimeNs t0 = now();
  const TimeNs attempt = (deadline - t0) / 4 > config_.period ? (deadline - t0) / 4 : config_.period;
  while (phase_ == Phase::done && !bus_off_) {
    const TimeNs t = now();
    poll(t);             // the firmware's heartbeat goes on; lost drives are known
    write(zero.data());  // controlword toward switch on disabled, zero torque
    sync(t);             // ... applied at this SYNC
    // Their TPDOs (not a collect of the loop: not in stats().reads / timeouts).
    const TimeNs wait_until = t + attempt < deadline ? t + attempt : deadline;
    for (int b = 0; b < config_.buses; ++b) drain(wait_until, b, true);
    synced_ = false;
    ++r.cycles;
    r.disabled = true;
    for (int d = 0; d < config_.drives; ++d) {
      const DriveView& v = views_[static_cast<std::size_t>(d)];
      r.disabled = r.disabled && (v.heartbeat_lost || v.state == cia402::State::switch_on_disabled ||
                                  v.state == cia402::State::fault);
    }
    if (r.disabled || now() >= deadline) break;
    // The rest of the period (one controlword step per SYNC, as in the loop).
    const TimeNs next = t + config_.period;
    while (now() < next && !bus_off_)
      for (int b = 0; b < config_.buses; ++b) drain(next, b, false);
  }
  nmt_all(NmtCommand::enter_pre_operational);
  return r;
}

void CanOpenMaster::nmt_all(NmtCommand c) {
  for (int b = 0; b < config_.buses; ++b) send(b, encode_nmt({c, 0}), now() + config_.period);
}

}  // namespace osftde::hal::canopen
