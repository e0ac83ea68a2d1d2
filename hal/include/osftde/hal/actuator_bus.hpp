// The actuator bus: what the control task reads from and writes to the drives,
// and the drives' lifecycle around the cycle.
//
// A Bus, as the control loop uses it (a template parameter, no virtual calls):
//   BringUp bring_up(TimeNs now);                     polled once per tick until done or failed
//                                                     (NMT, SDO configuration, PDO mapping, mode)
//   void request(DriveRequest r);                     enable / quick_stop / disable / shutdown:
//                                                     carried to the drives by the next write()
//   DriveSummary drives() const;                      what the drives last reported
//   void sync(TimeNs release);                        at the tick's release (CANopen SYNC), every
//                                                     tick, bring-up included (CANopen: the drives'
//                                                     first SYNC after NMT start is part of it)
//   BusResult collect(JointSample<Scalar, N>& out, TimeNs deadline);
//                                                     this cycle's samples, waiting no later
//                                                     than `deadline` (the bus's own clock)
//   BusResult write(const Vec<Scalar, N>& torque);    torque for the coming period
//   void poll(TimeNs now);                            slow rate: heartbeats, EMCY, bus state
//   const BusStats& stats() const;
// Implementations: sim::InProcessBus (the plant, in-process: bring-up and
// enabling are immediate, a quick stop is zero torque, the best it can do) and
// canopen::CanOpenBus (CiA 402 drives over CAN).
#pragma once

#include <array>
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

enum class BringUp : std::uint8_t { in_progress = 0, done, failed };

enum class DriveRequest : std::uint8_t { enable = 0, quick_stop, disable, shutdown };

inline const char* to_string(DriveRequest r) {
  switch (r) {
    case DriveRequest::enable: return "enable";
    case DriveRequest::quick_stop: return "quick_stop";
    case DriveRequest::disable: return "disable";
    case DriveRequest::shutdown: return "shutdown";
  }
  return "?";
}

// What the drives last reported, summed over the joints.
struct DriveSummary {
  bool all_enabled = false;   // every drive follows the torque command (CiA 402 operation enabled)
  bool all_stopped = false;   // every drive has stopped and holds (switch on disabled, brake on)
  bool any_fault = false;     // a drive is in fault or fault reaction
  bool any_quick_stop = false;  // a drive is in quick stop active (on its own or asked)
  bool link_lost = false;     // a drive's heartbeat timed out or its bus is off
};

// Per joint: valid this cycle, when its position was sampled, its drive state
// (CiA 402 state as hal::cia402::State, 0 where the bus has none).
struct JointStatus {
  bool valid = false;
  std::uint8_t drive_state = 0;
  TimeNs stamp = 0;
};

template <typename Scalar, int N>
struct JointSample {
  TimeNs stamp = 0;                  // when the positions were sampled (the cycle's SYNC)
  JointMeasurement<Scalar, N> joints{};
  std::array<JointStatus, N> joint{};
  std::uint32_t fault_bits = 0;      // bit i: drive i reports a fault
  bool valid = false;                // every joint valid
  // The flange's force/torque sensor, sampled with the joints where the bus has
  // one (step_types.hpp: the wrench the tool exerts ON the environment, in the
  // sensor's frame). Default invalid: no sensor. The in-process bus fills it
  // from a plant with a sensor; the CAN path does not carry it yet.
  WrenchMeasurement<Scalar> wrench{};
};

// Counters of the cyclic exchange (the CAN interfaces keep their own, CanStats).
struct BusStats {
  std::uint32_t reads = 0;              // collect() calls
  std::uint32_t writes = 0;             // write() calls
  std::uint32_t timeouts = 0;           // collects that ended at their deadline without every sample
  std::uint32_t rejected_commands = 0;  // non-finite torques replaced by zero
  std::uint32_t malformed_frames = 0;   // frames of a known COB-ID that did not decode
  std::uint32_t unexpected_frames = 0;  // frames of a COB-ID nobody consumes
  std::uint32_t tx_failures = 0;        // frames the interface did not send by their deadline
  std::uint32_t emergencies = 0;        // EMCY frames received
  std::uint32_t heartbeat_timeouts = 0; // a drive's heartbeat missed its consumer time
};

}  // namespace osftde::hal
