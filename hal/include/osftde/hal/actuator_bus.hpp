// The actuator bus: what the control task reads from and writes to the drives.
//
// A Bus, as the control loop uses it (a template parameter, no virtual calls):
//   BusResult read(JointSample<Scalar, N>& out);       latest joint state, stamped
//   BusResult write(const Vec<Scalar, N>& torque);     torque for the next period
//   const BusStats& stats() const;
// Implementations: sim::InProcessBus (the plant, in-process); the SocketCAN bus
// of a later issue fits the same shape.
#pragma once

#include <cstdint>

#include "osftde/step_types.hpp"
#include "osftde/hal/time.hpp"

namespace osftde::hal {

enum class BusResult : std::uint8_t {
  ok = 0,
  timeout,   // a drive did not answer in time; the sample is not valid
  rejected,  // a command was refused (non-finite or out of range); zero torque is applied instead
  fault,     // a drive reports a fault (see JointSample::fault_bits)
};

inline const char* to_string(BusResult r) {
  switch (r) {
    case BusResult::ok: return "ok";
    case BusResult::timeout: return "timeout";
    case BusResult::rejected: return "rejected";
    case BusResult::fault: return "fault";
  }
  return "?";
}

template <typename Scalar, int N>
struct JointSample {
  TimeNs stamp = 0;                  // when the positions were sampled
  JointMeasurement<Scalar, N> joints{};
  std::uint32_t fault_bits = 0;      // bit i: drive i reports a fault
  bool valid = false;
};

// Counters in the spirit of ArduPilot's CANIface stats.
struct BusStats {
  std::uint32_t reads = 0;
  std::uint32_t writes = 0;
  std::uint32_t timeouts = 0;
  std::uint32_t rejected_commands = 0;
  std::uint32_t malformed_frames = 0;
  std::uint32_t tx_overflows = 0;
  std::uint32_t bus_off = 0;
};

}  // namespace osftde::hal
