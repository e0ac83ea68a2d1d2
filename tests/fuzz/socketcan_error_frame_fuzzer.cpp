// libFuzzer target: the SocketCAN driver's error-frame decoding
// (hal/linux/socketcan.hpp: decode_error_frame, account_error_frame), pure
// functions, on a sequence of frames as a CAN_RAW socket would deliver them.
//
// Record layout (fuzz_frames.hpp), read as a raw can_id:
//   identifier word bits 0..11 -> can_id bits 0..11 (the error classes
//   CAN_ERR_TX_TIMEOUT .. CAN_ERR_CNT and two unknown ones); ctl bit 3 clear
//   -> CAN_ERR_FLAG set (an error frame), set -> a data frame; ctl bit 0 ->
//   CAN_RTR_FLAG, bit 1 -> CAN_EFF_FLAG; ctl bit 2 -> data passed as nullptr.
//   dlc: the whole byte; the data is handed over in a heap buffer of exactly
//   min(dlc, 8) bytes, so AddressSanitizer reports any read past it.
// Checked per frame:
//  - no CAN_ERR_FLAG: nothing decoded, account_error_frame changes nothing;
//  - every flag equals its class bit; fields from bytes past dlc read 0 (the
//    frame zero-padded to 8 bytes decodes identically); a reported state is a
//    valid CanBusState;
// and over the sequence, against a model kept here: the state follows the
// reported states; error_frames, no_ack, protocol_violations,
// controller_problems, error_warning / error_passive / bus_off entries and
// restarts count exactly what the header says; the CanStateChange returned
// agrees with the state before and after.
#include <linux/can.h>
#include <linux/can/error.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>

#include "fuzz_frames.hpp"
#include "osftde/hal/linux/socketcan.hpp"

namespace {

using namespace osftde::hal;

bool same(const CanErrorEvents& a, const CanErrorEvents& b) {
  return a.is_error_frame == b.is_error_frame && a.tx_timeout == b.tx_timeout &&
         a.lost_arbitration == b.lost_arbitration && a.controller_problem == b.controller_problem &&
         a.rx_overflow == b.rx_overflow && a.tx_overflow == b.tx_overflow &&
         a.protocol_violation == b.protocol_violation && a.protocol_type == b.protocol_type &&
         a.protocol_location == b.protocol_location && a.transceiver == b.transceiver &&
         a.transceiver_status == b.transceiver_status && a.no_ack == b.no_ack && a.bus_error == b.bus_error &&
         a.restarted == b.restarted && a.reports_state == b.reports_state &&
         (!a.reports_state || a.state == b.state) && a.has_error_counters == b.has_error_counters &&
         a.tx_error_counter == b.tx_error_counter && a.rx_error_counter == b.rx_error_counter;
}

bool valid(CanBusState s) { return static_cast<unsigned>(s) <= static_cast<unsigned>(CanBusState::bus_off); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CanBusState state = CanBusState::error_active;
  CanStats stats{};
  CanStats model{};
  CanBusState model_state = CanBusState::error_active;

  const std::size_t n = osftde::fuzz::record_count(size);
  for (std::size_t r = 0; r < n; ++r) {
    const osftde::fuzz::Record rec = osftde::fuzz::record_at(data, r);
    const unsigned word = rec.frame.id | (rec.frame.rtr ? 0x800u : 0u);
    canid_t id = word & 0x0FFFu;
    if ((rec.ctl & 0x8) == 0) id |= CAN_ERR_FLAG;
    if ((rec.ctl & 0x1) != 0) id |= CAN_RTR_FLAG;
    if ((rec.ctl & 0x2) != 0) id |= CAN_EFF_FLAG;
    const std::uint8_t dlc = rec.frame.dlc;
    const std::size_t len = dlc < CAN_ERR_DLC ? dlc : CAN_ERR_DLC;
    const bool null_data = (rec.ctl & 0x4) != 0;
    // Exactly `len` bytes on the heap (new[] of 0 is a valid, unreadable block).
    std::unique_ptr<std::uint8_t[]> exact(new std::uint8_t[len]);
    if (len > 0) std::memcpy(exact.get(), rec.frame.data.data(), len);
    const std::uint8_t* p = null_data ? nullptr : exact.get();

    const CanErrorEvents ev = decode_error_frame(id, p, dlc);
    std::uint8_t padded[CAN_ERR_DLC] = {};
    if (!null_data) std::memcpy(padded, rec.frame.data.data(), len);
    const CanErrorEvents ev8 = decode_error_frame(id, padded, null_data ? 0 : CAN_ERR_DLC);
    FUZZ_CHECK(same(ev, ev8));
    std::uint8_t d[CAN_ERR_DLC] = {};
    std::memcpy(d, padded, sizeof d);

    if ((id & CAN_ERR_FLAG) == 0) {
      FUZZ_CHECK(same(ev, CanErrorEvents{}));
    } else {
      FUZZ_CHECK(ev.is_error_frame);
      FUZZ_CHECK(ev.tx_timeout == ((id & CAN_ERR_TX_TIMEOUT) != 0));
      FUZZ_CHECK(ev.lost_arbitration == ((id & CAN_ERR_LOSTARB) != 0));
      FUZZ_CHECK(ev.no_ack == ((id & CAN_ERR_ACK) != 0));
      FUZZ_CHECK(ev.bus_error == ((id & CAN_ERR_BUSERROR) != 0));
      FUZZ_CHECK(ev.restarted == ((id & CAN_ERR_RESTARTED) != 0));
      FUZZ_CHECK(ev.transceiver == ((id & CAN_ERR_TRX) != 0));
      FUZZ_CHECK(ev.has_error_counters == ((id & CAN_ERR_CNT) != 0));
      FUZZ_CHECK(ev.protocol_violation == ((id & CAN_ERR_PROT) != 0 || (ev.bus_error && !ev.no_ack)));
      const bool crtl = (id & CAN_ERR_CRTL) != 0;
      FUZZ_CHECK(ev.rx_overflow == (crtl && (d[1] & CAN_ERR_CRTL_RX_OVERFLOW) != 0));
      FUZZ_CHECK(ev.tx_overflow == (crtl && (d[1] & CAN_ERR_CRTL_TX_OVERFLOW) != 0));
      FUZZ_CHECK(ev.controller_problem == (ev.rx_overflow || ev.tx_overflow || (crtl && d[1] == CAN_ERR_CRTL_UNSPEC)));
      FUZZ_CHECK(ev.protocol_type == ((id & CAN_ERR_PROT) != 0 ? d[2] : 0));
      FUZZ_CHECK(ev.protocol_location == ((id & CAN_ERR_PROT) != 0 ? d[3] : 0));
      FUZZ_CHECK(ev.transceiver_status == (ev.transceiver ? d[4] : 0));
      FUZZ_CHECK(ev.tx_error_counter == (ev.has_error_counters ? d[6] : 0));
      FUZZ_CHECK(ev.rx_error_counter == (ev.has_error_counters ? d[7] : 0));
      // The state reported: bus-off wins, then a controller state report, then a restart.
      bool reports = false;
      CanBusState want = CanBusState::error_active;
      if ((id & CAN_ERR_BUSOFF) != 0) {
        reports = true;
        want = CanBusState::bus_off;
      } else if (crtl && (d[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
        reports = true;
        want = CanBusState::error_passive;
      } else if (crtl && (d[1] & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
        reports = true;
        want = CanBusState::error_warning;
      } else if ((crtl && (d[1] & CAN_ERR_CRTL_ACTIVE) != 0) || ev.restarted) {
        reports = true;
      }
      FUZZ_CHECK(ev.reports_state == reports);
      if (reports) FUZZ_CHECK(valid(ev.state) && ev.state == want);
    }

    // The model of account_error_frame.
    const CanBusState before = state;
    CanStateChange expect = CanStateChange::none;
    if (ev.is_error_frame) {
      ++model.error_frames;
      if (ev.no_ack) ++model.no_ack;
      if (ev.protocol_violation) ++model.protocol_violations;
      if (ev.controller_problem || ev.tx_timeout || ev.transceiver) ++model.controller_problems;
      if (ev.restarted) ++model.restarts;
      if (ev.reports_state && ev.state != model_state) {
        const CanBusState prev = model_state;
        model_state = ev.state;
        if (model_state == CanBusState::error_warning) ++model.error_warning;
        if (model_state == CanBusState::error_passive) ++model.error_passive;
        if (model_state == CanBusState::bus_off) ++model.bus_off;
        if (model_state == CanBusState::bus_off) {
          expect = CanStateChange::entered_bus_off;
        } else if (prev == CanBusState::bus_off) {
          expect = CanStateChange::left_bus_off;
          if (!ev.restarted) ++model.restarts;
        } else {
          expect = CanStateChange::other;
        }
      }
    }
    const CanStateChange got = account_error_frame(ev, state, stats);
    FUZZ_CHECK(got == expect);
    FUZZ_CHECK(valid(state) && state == model_state);
    FUZZ_CHECK(got != CanStateChange::none || state == before);
    FUZZ_CHECK(stats.error_frames == model.error_frames && stats.no_ack == model.no_ack &&
               stats.protocol_violations == model.protocol_violations &&
               stats.controller_problems == model.controller_problems && stats.restarts == model.restarts &&
               stats.error_warning == model.error_warning && stats.error_passive == model.error_passive &&
               stats.bus_off == model.bus_off);
    // Counters account_error_frame does not own stay untouched.
    FUZZ_CHECK(stats.tx_frames == 0 && stats.rx_frames == 0 && stats.rx_dropped == 0 && stats.syscall_errors == 0);
  }
  return 0;
}
