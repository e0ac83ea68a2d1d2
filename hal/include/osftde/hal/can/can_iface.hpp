// One CAN interface (one bus), as the CANopen master and the drive emulator use
// it: classic CAN 2.0A base frames (CANopen uses 11-bit identifiers only),
// non-blocking sends, receives that wait no later than an absolute deadline,
// error frames decoded into a bus state. A thin virtual interface: this is a
// slow I/O edge next to the system calls behind it (ArduPilot's
// AP_HAL::CANIface has the same shape).
//
// Return conventions (every call returns one CanResult, nothing throws):
//   send():    ok (queued to the controller), tx_overflow (the queue stayed full
//              until the deadline: the frame was not sent), bus_off, error;
//   receive(): ok (one frame in `out`), timeout (nothing arrived by the
//              deadline), bus_off, error.
// Error frames are consumed by the interface (they update state() and
// stats()) and are never returned as data frames.
//
// Implementations: hal/linux SocketCanIface (Linux SocketCAN, vcan or real
// controllers); sim VirtualCanBus (an in-memory bus for unit tests, no threads).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "osftde/hal/time.hpp"

namespace osftde::hal {

struct CanFrame {
  std::uint32_t id = 0;  // 11-bit identifier (COB-ID)
  std::uint8_t dlc = 0;  // data length code, 0..8
  bool rtr = false;      // remote transmission request (CANopen does not use it)
  std::array<std::uint8_t, 8> data{};
  TimeNs stamp = 0;      // receive stamp of the interface's monotonic clock; 0 if none
};

// A receive filter: a frame is accepted when (frame.id & mask) == (id & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0x7FF;
};

enum class CanResult : std::uint8_t { ok = 0, timeout, tx_overflow, bus_off, error };

inline const char* to_string(CanResult r) {
  switch (r) {
    case CanResult::ok: return "ok";
    case CanResult::timeout: return "timeout";
    case CanResult::tx_overflow: return "tx_overflow";
    case CanResult::bus_off: return "bus_off";
    case CanResult::error: return "error";
  }
  return "?";
}

// The fault confinement state of the local controller (ISO 11898-1), as its
// error frames report it.
enum class CanBusState : std::uint8_t { error_active = 0, error_warning, error_passive, bus_off };

inline const char* to_string(CanBusState s) {
  switch (s) {
    case CanBusState::error_active: return "error_active";
    case CanBusState::error_warning: return "error_warning";
    case CanBusState::error_passive: return "error_passive";
    case CanBusState::bus_off: return "bus_off";
  }
  return "?";
}

// Every counter is written by the interface; none is decorative.
struct CanStats {
  std::uint64_t tx_frames = 0;            // frames handed to the controller
  std::uint64_t rx_frames = 0;            // data frames returned by receive()
  std::uint64_t tx_overflows = 0;         // sends that found the queue full (ENOBUFS/EAGAIN), each retry counted
  std::uint64_t tx_dropped = 0;           // sends given up at their deadline
  std::uint64_t rx_dropped = 0;           // frames the kernel dropped for a full receive queue (SO_RXQ_OVFL)
  std::uint64_t rx_timeouts = 0;          // receive() calls that reached their deadline
  std::uint64_t error_frames = 0;         // error frames decoded
  std::uint64_t error_warning = 0;        // entries into error warning
  std::uint64_t error_passive = 0;        // entries into error passive
  std::uint64_t bus_off = 0;              // entries into bus-off
  std::uint64_t restarts = 0;             // recoveries from bus-off (controller restarted)
  std::uint64_t no_ack = 0;               // transmissions nobody acknowledged
  std::uint64_t controller_problems = 0;  // controller problems other than the state (overflows, ...)
  std::uint64_t protocol_violations = 0;  // bit, form, stuff errors reported by the controller
  std::uint64_t syscall_errors = 0;       // other failed system calls (errno recorded in last_errno)
  int last_errno = 0;
};

class CanIface {
 public:
  virtual ~CanIface() = default;
  virtual CanResult send(const CanFrame& frame, TimeNs deadline) = 0;
  virtual CanResult receive(CanFrame& out, TimeNs deadline) = 0;
  // Replaces the receive filters (at most kMaxFilters); an empty set receives nothing.
  virtual bool set_filters(const CanFilter* filters, std::size_t count) = 0;
  virtual CanBusState state() const = 0;
  virtual const CanStats& stats() const = 0;
  // The interface's monotonic clock, the one deadlines and stamps refer to.
  virtual TimeNs now() const = 0;
  static constexpr std::size_t kMaxFilters = 64;
};

}  // namespace osftde::hal
