// The control task and its supervision, over any Bus and any controller.
//
// Each control cycle: read the bus; on a valid sample run the controller's
// step() with the task references for this instant and write its torque. The
// reaction to bad input is defined here, in one place:
//  - a sample that is not valid (drive timeout) or carries fault bits: the
//    cycle commands zero torque; after `max_missed_samples` consecutive bad
//    cycles the task latches a safe stop;
//  - a controller fault (non-finite input or output): safe stop;
//  - a bus that rejects a command: safe stop;
//  - the supervision task (slower rate) latches a safe stop when the watchdog
//    the control task kicks has expired.
// In safe stop the task commands zero torque every cycle (safe torque off)
// until reset(); braking is the drives' job once torque is off.
#pragma once

#include <cstdint>

#include "osftde/step_types.hpp"
#include "osftde/hal/actuator_bus.hpp"
#include "osftde/hal/trace.hpp"
#include "osftde/hal/watchdog.hpp"

namespace osftde::hal {

enum class SafeStopReason : std::uint8_t { none = 0, missed_samples, drive_fault, controller_fault, bus_rejected, watchdog };

inline const char* to_string(SafeStopReason r) {
  switch (r) {
    case SafeStopReason::none: return "none";
    case SafeStopReason::missed_samples: return "missed_samples";
    case SafeStopReason::drive_fault: return "drive_fault";
    case SafeStopReason::controller_fault: return "controller_fault";
    case SafeStopReason::bus_rejected: return "bus_rejected";
    case SafeStopReason::watchdog: return "watchdog";
  }
  return "?";
}

template <typename Bus, typename Controller>
class ControlTask {
 public:
  using Scalar = typename Controller::Scalar;
  static constexpr int N = Controller::N;
  using References = typename Controller::References;

  struct Config {
    int max_missed_samples = 3;
    TimeNs watchdog_timeout = 5 * kNsPerMs;
  };

  ControlTask(Bus& bus, Controller& controller, TraceSink& trace, const Config& config)
      : bus_(bus), controller_(controller), trace_(trace), config_(config), watchdog_(config.watchdog_timeout) {}

  // One control cycle at time `now`. `references_at(stamp)` gives the task
  // references for the instant the sample was taken. Returns the torque commanded.
  template <typename ReferenceSource>
  const Vec<Scalar, N>& cycle(TimeNs now, ReferenceSource&& references_at) {
    JointSample<Scalar, N> sample;
    const BusResult r = bus_.read(sample);
    command_.setZero();
    last_status_ = StepStatus::ok;
    if (stop_reason_ == SafeStopReason::none) {
      if (r != BusResult::ok || !sample.valid || sample.fault_bits != 0) {
        trace_.event(now, TraceEvent::bus_error, static_cast<std::int64_t>(r));
        if (sample.fault_bits != 0) {
          safe_stop(now, SafeStopReason::drive_fault);
        } else if (++missed_ > config_.max_missed_samples) {
          safe_stop(now, SafeStopReason::missed_samples);
        }
      } else {
        missed_ = 0;
        const StepOutput<Scalar, N> out = controller_.step(sample.joints, references_at(sample.stamp));
        last_status_ = out.status;
        if (is_fault(out.status)) {
          trace_.event(now, TraceEvent::controller_fault, static_cast<std::int64_t>(out.status));
          safe_stop(now, SafeStopReason::controller_fault);
        } else {
          command_ = out.torque;
        }
      }
    }
    if (bus_.write(command_) != BusResult::ok && stop_reason_ == SafeStopReason::none) {
      safe_stop(now, SafeStopReason::bus_rejected);
      command_.setZero();
      bus_.write(command_);
    }
    watchdog_.kick(now);
    last_sample_ = sample;
    return command_;
  }

  // Supervision (slower rate): the watchdog.
  void supervise(TimeNs now) {
    if (stop_reason_ == SafeStopReason::none && watchdog_.expired(now)) {
      trace_.event(now, TraceEvent::watchdog_expired, 0);
      safe_stop(now, SafeStopReason::watchdog);
      command_.setZero();
      bus_.write(command_);
    }
  }

  void reset() {
    stop_reason_ = SafeStopReason::none;
    missed_ = 0;
    controller_.reset();
  }

  bool stopped() const { return stop_reason_ != SafeStopReason::none; }
  SafeStopReason stop_reason() const { return stop_reason_; }
  StepStatus last_status() const { return last_status_; }
  const JointSample<Scalar, N>& last_sample() const { return last_sample_; }
  const Vec<Scalar, N>& command() const { return command_; }

 private:
  void safe_stop(TimeNs now, SafeStopReason why) {
    stop_reason_ = why;
    trace_.event(now, TraceEvent::safe_stop, static_cast<std::int64_t>(why));
  }

  Bus& bus_;
  Controller& controller_;
  TraceSink& trace_;
  Config config_;
  Watchdog watchdog_;
  Vec<Scalar, N> command_ = Vec<Scalar, N>::Zero();
  JointSample<Scalar, N> last_sample_{};
  StepStatus last_status_ = StepStatus::ok;
  SafeStopReason stop_reason_ = SafeStopReason::none;
  int missed_ = 0;
};

}  // namespace osftde::hal
