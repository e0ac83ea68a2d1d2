// CanIface over Linux SocketCAN: one raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW)
// bound to one interface (vcan0, can0, ...).
//
// - open() reports a failure as errno + text (EAFNOSUPPORT: this kernel has no
//   CAN support; ENODEV: no such interface; ...) and never throws. Nothing is
//   allocated after open(): fixed buffers, no std::string.
// - The socket is non-blocking; receive() waits in ppoll() until its deadline
//   (EINTR resumed with the remaining time), send() retries a full queue
//   (ENOBUFS/EAGAIN) until its deadline and then drops the frame. Never fatal.
// - Receive filters are kernel filters (CAN_RAW_FILTER): what passes is exactly
//   what receive() returns. 29-bit frames are rejected by every filter (CAN_EFF_FLAG
//   in the mask); remote frames of a matching id are returned with rtr = true
//   (CiA 301 node guarding uses them). After open() and before set_filters()
//   every base frame passes. Frames queued before a set_filters() are checked
//   against the new set until the queue has been empty once.
// - Error frames (CAN_RAW_ERR_FILTER) are decoded by decode_error_frame() and
//   account_error_frame() below, pure functions, into state() and stats(); they
//   are never returned as data frames. The state follows the error frames that
//   receive() has read: a caller that only sends sees a bus-off latch until it
//   calls receive() again (the CANopen master receives every cycle).
// - Bus-off: this driver does not restart the controller. The kernel does,
//   after `ip link set canX type can restart-ms N` (or once on
//   `ip link set canX type can restart`), and then sends CAN_ERR_RESTARTED,
//   which brings state() back to error_active (so does CAN_ERR_CRTL_ACTIVE from
//   controllers that report recovery). receive() returns bus_off as soon as it
//   reads the bus-off report; while bus-off, send() returns bus_off without
//   writing, and receive() returns bus_off where it would time out.
// - Receive stamps: SO_TIMESTAMPNS, the kernel's stamp when the frame entered
//   the stack. It is CLOCK_REALTIME; it is converted to CLOCK_MONOTONIC with an
//   offset sampled at open() and re-sampled each time receive() goes to wait,
//   so a step of the wall clock (settimeofday, an NTP step) affects at most the
//   frames already queued. (Slewing moves both clocks alike.) No socket option
//   stamps in CLOCK_MONOTONIC; hardware stamps (SO_TIMESTAMPING) would be the
//   better choice on controllers that have them.
// - SO_RXQ_OVFL: the kernel's cumulative drop count of this socket arrives with
//   the next frame queued after the drops; rx_dropped adds the differences.
//
// One thread uses one SocketCanIface (no locking).
#pragma once

#include <linux/can.h>

#include <cstddef>
#include <cstdint>
#include <ctime>

#include "osftde/hal/can/can_iface.hpp"

namespace osftde::hal {

// What one error frame reports (linux/can/error.h), bit by bit.
struct CanErrorEvents {
  bool is_error_frame = false;      // CAN_ERR_FLAG was set; nothing below is valid otherwise
  bool tx_timeout = false;          // CAN_ERR_TX_TIMEOUT (the netdevice driver's watchdog)
  bool lost_arbitration = false;    // CAN_ERR_LOSTARB (normal on a shared bus; not subscribed)
  bool controller_problem = false;  // CAN_ERR_CRTL other than a state report: overflows, unspecified
  bool rx_overflow = false;         // CAN_ERR_CRTL_RX_OVERFLOW
  bool tx_overflow = false;         // CAN_ERR_CRTL_TX_OVERFLOW
  bool protocol_violation = false;  // CAN_ERR_PROT, or a bus error that is not a missing ACK
  std::uint8_t protocol_type = 0;      // data[2]: CAN_ERR_PROT_BIT, _FORM, _STUFF, ...
  std::uint8_t protocol_location = 0;  // data[3]: CAN_ERR_PROT_LOC_*
  bool transceiver = false;         // CAN_ERR_TRX
  std::uint8_t transceiver_status = 0;  // data[4]
  bool no_ack = false;              // CAN_ERR_ACK
  bool bus_error = false;           // CAN_ERR_BUSERROR
  bool restarted = false;           // CAN_ERR_RESTARTED
  bool reports_state = false;       // the frame says which state the controller is in now
  CanBusState state = CanBusState::error_active;  // valid if reports_state
  bool has_error_counters = false;  // CAN_ERR_CNT
  std::uint8_t tx_error_counter = 0;  // data[6]
  std::uint8_t rx_error_counter = 0;  // data[7]
};

// Decodes one frame as received from a CAN_RAW socket. `data` holds `dlc`
// bytes (a dlc above 8 counts as 8); bytes past dlc read as 0 ("unspecified").
// Unknown bits are ignored.
CanErrorEvents decode_error_frame(canid_t id, const std::uint8_t* data, std::uint8_t dlc);

// What account_error_frame() did to the bus state.
enum class CanStateChange : std::uint8_t { none = 0, entered_bus_off, left_bus_off, other };

// Applies decoded events to the bus state and the counters: error_frames;
// entries into error_warning / error_passive / bus_off (a transition into that
// state from any other, up or down); restarts (CAN_ERR_RESTARTED, or leaving
// bus-off on a controller's own state report); no_ack; controller_problems
// (CRTL overflows or unspecified, TX timeout, transceiver); protocol_violations.
CanStateChange account_error_frame(const CanErrorEvents& ev, CanBusState& state, CanStats& stats);

class SocketCanIface final : public CanIface {
 public:
  SocketCanIface() = default;
  ~SocketCanIface() override;
  SocketCanIface(const SocketCanIface&) = delete;
  SocketCanIface& operator=(const SocketCanIface&) = delete;

  // Opens and binds the socket; false on failure, with error_code() (errno)
  // and error_text() saying what failed and what to do. May be called again
  // after a failure or close().
  bool open(const char* ifname);
  void close();
  bool is_open() const { return fd_ >= 0; }
  int error_code() const { return error_code_; }
  const char* error_text() const { return error_text_; }
  const char* ifname() const { return ifname_; }

  CanResult send(const CanFrame& frame, TimeNs deadline) override;
  CanResult receive(CanFrame& out, TimeNs deadline) override;
  bool set_filters(const CanFilter* filters, std::size_t count) override;
  CanBusState state() const override { return state_; }
  const CanStats& stats() const override { return stats_; }
  TimeNs now() const override;

  // How long send() waits before retrying after ENOBUFS: the device queue is
  // full, and poll(POLLOUT) does not see that queue (it reports the socket's
  // send buffer), so it would return at once. About one frame at 1 Mbit/s.
  static constexpr TimeNs kTxRetryPause = 100 * kNsPerUs;

 private:
  bool fail(int err, const char* step, const char* hint);
  void sample_clock_offset();
  TimeNs to_monotonic(const timespec& realtime) const;
  void record_syscall_error(int err);

  int fd_ = -1;
  CanBusState state_ = CanBusState::error_active;
  CanStats stats_{};
  can_filter filters_[kMaxFilters] = {};  // as given to the kernel
  std::size_t filter_count_ = 0;
  bool recheck_filters_ = false;       // frames queued under the previous filters may be pending
  std::uint32_t kernel_drops_ = 0;     // last cumulative SO_RXQ_OVFL value
  TimeNs realtime_to_monotonic_ = 0;   // CLOCK_MONOTONIC - CLOCK_REALTIME
  int error_code_ = 0;
  char ifname_[16] = {};               // IFNAMSIZ
  char error_text_[192] = {};
};

}  // namespace osftde::hal
