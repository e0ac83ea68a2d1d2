// The control task and its supervision, over any Bus and any controller, with
// the drives' lifecycle around the control cycle:
//
//   bringing_up -> enabling -> running -> stopping -> stopped
//   and to fault from bringing_up (the drives could not be configured) or
//   from stopping (they did not report standstill within stop_timeout).
//
// Each tick (the control task runs first, at the tick's release): the bus's
// SYNC; in bringing_up the bus's bring-up step; otherwise this cycle's samples
// (collected with a deadline), then the mode's work, then the torque (and with
// it the drives' controlword) written. Every mode change is traced
// (TraceEvent::mode_change, value = ControlMode).
//
// The reaction to each fault is one table, kFaultReactions below, not spread
// over branches: what the drives are asked to do, and whether the task goes on
// cycling. Zero torque is what the task commands in every cycle after a fault;
// the drives do better where they can (a CiA 402 quick stop decelerates the
// joint and then applies the brake).
//
// The watchdog (watchdog.hpp): the task kicks it at the start of every cycle;
// a monitor outside the task (control_monitor.hpp: a thread or a timer
// interrupt that keeps running when this task stalls) latches a stop when the
// kicks stop coming, and commands the drives itself. The task obeys the latch
// at the start of its next cycle and again just before it writes (a cycle that
// stalled in the controller's step writes zero, not the torque it computed):
// reason watchdog, mode fault at once (the monitor has taken the drives out of
// operational, so the task cannot see them stop), zero torque from then on.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#include "osftde/step_types.hpp"
#include "osftde/hal/actuator_bus.hpp"
#include "osftde/hal/safety_envelope.hpp"
#include "osftde/hal/trace.hpp"
#include "osftde/hal/watchdog.hpp"

namespace osftde::hal {

enum class ControlMode : std::uint8_t { bringing_up = 0, enabling, running, stopping, stopped, fault };

inline const char* to_string(ControlMode m) {
  switch (m) {
    case ControlMode::bringing_up: return "bringing_up";
    case ControlMode::enabling: return "enabling";
    case ControlMode::running: return "running";
    case ControlMode::stopping: return "stopping";
    case ControlMode::stopped: return "stopped";
    case ControlMode::fault: return "fault";
  }
  return "?";
}

enum class SafeStopReason : std::uint8_t {
  none = 0,
  missed_samples,    // more than max_missed_samples cycles in a row without a valid sample
  drive_fault,       // a drive reports fault (CiA 402 fault / fault reaction, EMCY)
  drive_left_enabled,// a drive left operation enabled on its own (its own quick stop: lost heartbeat, RPDO timeout)
  controller_fault,  // non-finite input or output of the controller
  bus_rejected,      // the bus refused a command
  watchdog,          // the control task stalled: its monitor latched the stop (control_monitor.hpp)
  link_lost,         // a drive's heartbeat timed out, or its bus went off
  bring_up_failed,   // the drives could not be configured
  enable_timeout,    // the drives did not reach operation enabled in time
  stop_timeout,      // the drives did not report standstill in time after a stop
  requested,         // the operator asked for a stop (SIGINT, end of the run)
  invalid_configuration,  // no valid safety envelope (or period) stated: the task does not start
  joint_position_limit,   // a joint outside its range (SafetyEnvelope::position_min/max)
  joint_velocity_limit,   // a joint faster than its velocity limit
  contact_force_limit,    // the force/torque sensor reads more than SafetyEnvelope::force_limit
  force_sensor_lost,      // a force limit is stated and the sample has no usable reading
};

inline const char* to_string(SafeStopReason r) {
  switch (r) {
    case SafeStopReason::none: return "none";
    case SafeStopReason::missed_samples: return "missed_samples";
    case SafeStopReason::drive_fault: return "drive_fault";
    case SafeStopReason::drive_left_enabled: return "drive_left_enabled";
    case SafeStopReason::controller_fault: return "controller_fault";
    case SafeStopReason::bus_rejected: return "bus_rejected";
    case SafeStopReason::watchdog: return "watchdog";
    case SafeStopReason::link_lost: return "link_lost";
    case SafeStopReason::bring_up_failed: return "bring_up_failed";
    case SafeStopReason::enable_timeout: return "enable_timeout";
    case SafeStopReason::stop_timeout: return "stop_timeout";
    case SafeStopReason::requested: return "requested";
    case SafeStopReason::invalid_configuration: return "invalid_configuration";
    case SafeStopReason::joint_position_limit: return "joint_position_limit";
    case SafeStopReason::joint_velocity_limit: return "joint_velocity_limit";
    case SafeStopReason::contact_force_limit: return "contact_force_limit";
    case SafeStopReason::force_sensor_lost: return "force_sensor_lost";
  }
  return "?";
}

// What each fault asks of the drives, in one place.
struct FaultReaction {
  SafeStopReason reason;
  DriveRequest drives;  // quick_stop: decelerate, then brake; disable: torque off at once, brake
};
inline constexpr FaultReaction kFaultReactions[] = {
    {SafeStopReason::missed_samples, DriveRequest::quick_stop},
    {SafeStopReason::drive_fault, DriveRequest::quick_stop},         // the others stop too; the faulted one reacts itself
    {SafeStopReason::drive_left_enabled, DriveRequest::quick_stop},
    {SafeStopReason::controller_fault, DriveRequest::quick_stop},
    {SafeStopReason::bus_rejected, DriveRequest::quick_stop},
    {SafeStopReason::watchdog, DriveRequest::quick_stop},            // the monitor has stopped the drives already (NMT)
    {SafeStopReason::link_lost, DriveRequest::quick_stop},           // the drive on the lost link stops on its own timeout
    {SafeStopReason::bring_up_failed, DriveRequest::disable},        // nothing was enabled: keep it so
    {SafeStopReason::enable_timeout, DriveRequest::disable},
    {SafeStopReason::stop_timeout, DriveRequest::disable},           // the quick stop did not finish: torque off, brake
    {SafeStopReason::requested, DriveRequest::quick_stop},
    {SafeStopReason::invalid_configuration, DriveRequest::disable},  // before bring-up: nothing is touched
    {SafeStopReason::joint_position_limit, DriveRequest::quick_stop},  // decelerate on the drives' ramp, then brake
    {SafeStopReason::joint_velocity_limit, DriveRequest::quick_stop},
    {SafeStopReason::contact_force_limit, DriveRequest::quick_stop},  // zero torque at once: the arm backs off the surface
    {SafeStopReason::force_sensor_lost, DriveRequest::quick_stop},
};
constexpr DriveRequest reaction_to(SafeStopReason r) {
  for (const auto& f : kFaultReactions)
    if (f.reason == r) return f.drives;
  return DriveRequest::disable;
}

// What the task commands in a running cycle without a valid sample (before
// max_missed_samples end the run): the last torque again, as a drive holds its
// last set point when no new one comes, or zero (the arm sags meanwhile).
enum class MissedSampleTorque : std::uint8_t { hold_last = 0, zero };

// Whether a controller's step takes the force/torque sensor's reading
// (the contact modes of GaussController and OsftdeController): the task
// then passes the sample's wrench, as the bus delivered it (invalid without a
// sensor; a controller whose tasks read none ignores it).
template <typename, typename Controller, typename... Args>
struct StepTakesWrench : std::false_type {};
template <typename Controller, typename... Args>
struct StepTakesWrench<std::void_t<decltype(std::declval<Controller&>().step(std::declval<const Args&>()...))>,
                       Controller, Args...> : std::true_type {};

template <typename Bus, typename Controller>
class ControlTask {
 public:
  using Scalar = typename Controller::Scalar;
  static constexpr int N = Controller::N;
  using References = typename Controller::References;

  struct Config {
    int max_missed_samples = 3;
    MissedSampleTorque missed_sample_torque = MissedSampleTorque::hold_last;
    TimeNs collect_timeout = 500 * kNsPerUs;  // after the SYNC, on the bus's clock
    TimeNs enable_timeout = 2 * kNsPerS;      // enabling -> running, on the loop's clock
    TimeNs stop_timeout = 2 * kNsPerS;        // stopping -> stopped
    TimeNs period = kNsPerMs;                 // the control period: samples' spacing (run_control_loop sets it)
    // Cycles from writing a torque to the drives applying it: 0, at once (the
    // in-process bus, a drive that actuates an RPDO on receipt); 1, at the
    // next SYNC (a CiA 301 synchronous RPDO as drives actuate it). Only the
    // time-delay estimate reads it: it must know which torque acted when.
    int actuation_delay = 0;
    // The limits every command is brought within last, and the joint range
    // (safety_envelope.hpp). Required: the default (NaN) does not start.
    SafetyEnvelope<Scalar, N> envelope{};
    // The watchdog the task kicks, shared with a monitor outside it (the
    // monitor's timeout is its own). Null: the task's own, which nothing
    // outside watches (a run without a monitor).
    Watchdog* watchdog = nullptr;
  };

  ControlTask(Bus& bus, Controller& controller, TraceSink& trace, const Config& config)
      : bus_(bus),
        controller_(controller),
        trace_(trace),
        config_(config),
        watchdog_(config.watchdog != nullptr ? *config.watchdog : own_watchdog_),
        config_valid_(config.envelope.valid() && config.period > 0 &&
                      (config.actuation_delay == 0 || config.actuation_delay == 1)) {}

  // One control cycle at time `now` (the tick's release). `references_at(stamp)`
  // gives the task references for the instant the sample was taken. Returns
  // the torque commanded.
  template <typename ReferenceSource>
  const Vec<Scalar, N>& cycle(TimeNs now, ReferenceSource&& references_at) {
    command_.setZero();
    last_status_ = StepStatus::ok;
    watchdog_.kick();
    if (watchdog_.tripped()) obey_watchdog(now);
    if (!config_valid_) {  // the bus is never touched: fault on the first tick, then nothing
      stop(now, SafeStopReason::invalid_configuration);
      return command_;
    }
    bus_.sync(now);
    if (mode_ == ControlMode::bringing_up) {
      const BringUp b = bus_.bring_up(now);
      if (b == BringUp::failed) {
        stop(now, SafeStopReason::bring_up_failed);
        set_mode(now, ControlMode::fault);
        return command_;
      }
      if (b == BringUp::in_progress) return command_;
      bus_.request(DriveRequest::enable);
      set_mode(now, ControlMode::enabling);
    }
    if (mode_ == ControlMode::fault) {
      bus_.write(command_);
      return command_;
    }
    JointSample<Scalar, N> sample;
    const BusResult r = bus_.collect(sample, bus_deadline(now));
    last_sample_ = sample;
    const DriveSummary drives = bus_.drives();
    if (mode_ == ControlMode::enabling) {
      if (drives.any_fault) {
        stop(now, SafeStopReason::drive_fault);
      } else if (drives.all_enabled) {
        set_mode(now, ControlMode::running);  // and control on this very sample
      } else if (now - mode_since_ > config_.enable_timeout) {
        stop(now, SafeStopReason::enable_timeout);
      }
    }
    if (mode_ == ControlMode::running) run(now, r, sample, drives, references_at);
    if (mode_ == ControlMode::stopping) {
      if (drives.all_stopped) {
        set_mode(now, ControlMode::stopped);
      } else if (now - mode_since_ > config_.stop_timeout) {
        // The drives did not report standstill: torque off (their brakes) and
        // fault, keeping the reason the stop began with.
        trace_.event(now, TraceEvent::safe_stop, static_cast<std::int64_t>(SafeStopReason::stop_timeout));
        bus_.request(reaction_to(SafeStopReason::stop_timeout));
        set_mode(now, ControlMode::fault);
      }
    }
    if (mode_ == ControlMode::running) command_ = config_.envelope.apply(command_, sent_, period_s());
    if (watchdog_.tripped()) {  // latched while this cycle ran (a stall in the step): its torque is not sent
      obey_watchdog(now);
      command_.setZero();
    }
    if (bus_.write(command_) != BusResult::ok && mode_ == ControlMode::running) {
      stop(now, SafeStopReason::bus_rejected);
      command_.setZero();
      bus_.write(command_);  // (a rejected command is applied as zero too)
    }
    wrote(now);
    return command_;
  }

  // Supervision (slower rate): the bus's slow work (heartbeats, EMCY, bus
  // state). It runs in the control task's thread, so it cannot see that thread
  // stall (the monitor does), but it obeys the monitor's latch before it judges
  // the bus: after a stall the drives' heartbeats have timed out too, and the
  // stop's reason is the stall (watchdog), not the link it caused.
  void supervise(TimeNs now) {
    if (watchdog_.tripped()) obey_watchdog(now);
    bus_.poll(now);
    if (mode_ == ControlMode::running && bus_.drives().link_lost) stop(now, SafeStopReason::link_lost);
  }

  // An orderly stop asked from outside (end of the run, SIGINT): a quick stop.
  void request_stop(TimeNs now) {
    if (mode_ == ControlMode::fault || mode_ == ControlMode::stopped) return;
    if (stop_reason_ == SafeStopReason::none) stop(now, SafeStopReason::requested);
  }

  // Back to enabling after a stop (the operator's reset): the latch is cleared
  // and the drives asked to enable again. Not after the watchdog: its monitor
  // took the drives out of operational, so a new bring-up is needed (a new
  // task and watchdog).
  void reset() {
    if (mode_ == ControlMode::bringing_up || !config_valid_ || watchdog_.tripped()) return;
    stop_reason_ = SafeStopReason::none;
    missed_ = 0;
    stepped_ = false;
    last_step_torque_.setZero();
    controller_.reset();
    bus_.request(DriveRequest::enable);
    mode_ = ControlMode::enabling;
  }

  bool stopped() const { return stop_reason_ != SafeStopReason::none; }
  SafeStopReason stop_reason() const { return stop_reason_; }
  ControlMode mode() const { return mode_; }
  StepStatus last_status() const { return last_status_; }
  // Telemetry: the last step's task conditioning (StepOutput::conditioning).
  Scalar last_conditioning() const { return last_conditioning_; }
  const JointSample<Scalar, N>& last_sample() const { return last_sample_; }
  const Vec<Scalar, N>& command() const { return command_; }

 private:
  template <typename ReferenceSource>
  void run(TimeNs now, BusResult r, const JointSample<Scalar, N>& sample, const DriveSummary& drives,
           ReferenceSource&& references_at) {
    if (drives.any_fault || sample.fault_bits != 0) {
      trace_.event(now, TraceEvent::bus_error, static_cast<std::int64_t>(r));
      stop(now, SafeStopReason::drive_fault);
      return;
    }
    if (!drives.all_enabled) {
      stop(now, SafeStopReason::drive_left_enabled);
      return;
    }
    if (r != BusResult::ok || !sample.valid) {
      trace_.event(now, TraceEvent::bus_error, static_cast<std::int64_t>(r));
      if (++missed_ > config_.max_missed_samples) {
        stop(now, SafeStopReason::missed_samples);
      } else if (config_.missed_sample_torque == MissedSampleTorque::hold_last) {
        command_ = last_step_torque_;
      }
      return;
    }
    missed_ = 0;
    // The supervisor's joint limits, before the controller sees the sample.
    const JointLimitCrossing crossed = config_.envelope.beyond(sample.joints);
    if (crossed != JointLimitCrossing::none) {
      stop(now, crossed == JointLimitCrossing::position ? SafeStopReason::joint_position_limit
                                                        : SafeStopReason::joint_velocity_limit);
      return;
    }
    // The contact force, when a limit is stated (a force/torque sensor in the sample).
    const ForceCrossing pressed = config_.envelope.beyond_force(sample.wrench);
    if (pressed != ForceCrossing::none) {
      stop(now, pressed == ForceCrossing::over_limit ? SafeStopReason::contact_force_limit
                                                     : SafeStopReason::force_sensor_lost);
      return;
    }
    const StepOutput<Scalar, N> out = step(now, sample, references_at(sample.stamp));
    last_status_ = out.status;
    if (is_fault(out.status)) {
      trace_.event(now, TraceEvent::controller_fault, static_cast<std::int64_t>(out.status));
      stop(now, SafeStopReason::controller_fault);
      return;
    }
    last_conditioning_ = out.conditioning;
    command_ = config_.envelope.shield(out.torque, sample.joints);  // the joint-limit shield (top priority)
    last_step_torque_ = command_;
  }

  // The controller's step, told (where it keeps a history) what happened since
  // its last step: how many periods apart the samples are, and the mean
  // torque the drives held over that time (each written command weighted by
  // how long it was held: zero in cycles without a sample, one command
  // through skipped ticks).
  template <typename Refs>
  StepOutput<Scalar, N> step(TimeNs now, const JointSample<Scalar, N>& sample, const Refs& refs) {
    if constexpr (Controller::kTakesStepInterval) {
      StepInterval<Scalar, N> since;
      hold(now, held_torque_);  // the torque held up to this sample
      if (stepped_) {
        const TimeNs elapsed = sample.stamp - last_step_stamp_;
        since.periods = static_cast<int>((elapsed + config_.period / 2) / config_.period);
        if (elapsed <= 0) since.periods = 0;  // not after the last sample: the controller starts afresh
        since.applied_torque = held_periods_ > Scalar(0) ? Vec<Scalar, N>(held_integral_ / held_periods_) : held_torque_;
      }
      held_integral_.setZero();
      held_periods_ = Scalar(0);
      stepped_ = true;
      last_step_stamp_ = sample.stamp;
      if constexpr (StepTakesWrench<void, Controller, JointMeasurement<Scalar, N>, Refs, StepInterval<Scalar, N>,
                                    WrenchMeasurement<Scalar>>::value) {
        return controller_.step(sample.joints, refs, since, sample.wrench);
      } else {
        return controller_.step(sample.joints, refs, since);
      }
    } else if constexpr (StepTakesWrench<void, Controller, JointMeasurement<Scalar, N>, Refs,
                                         WrenchMeasurement<Scalar>>::value) {
      return controller_.step(sample.joints, refs, sample.wrench);
    } else {
      return controller_.step(sample.joints, refs);
    }
  }

  // command_ was written at `now`: it acts from now, or from the next cycle on
  // with an actuation delay (then the one written before acts from now).
  void wrote(TimeNs now) {
    sent_ = command_;
    if (config_.actuation_delay == 0) {
      hold(now, command_);
    } else {
      hold(now, written_before_);
      written_before_ = command_;
    }
  }

  // Book the torque held since the last booking, then hold `torque` from `now`.
  void hold(TimeNs now, const Vec<Scalar, N>& torque) {
    if (held_since_ != kNever && now > held_since_) {
      const Scalar w = Scalar(now - held_since_) / Scalar(config_.period);  // in periods: 1 exactly for one
      held_integral_ += w * held_torque_;
      held_periods_ += w;
    }
    held_torque_ = torque;
    held_since_ = now;
  }

  TimeNs bus_deadline(TimeNs) const { return bus_.now() + config_.collect_timeout; }
  Scalar period_s() const { return Scalar(static_cast<double>(config_.period) * 1e-9); }

  // The monitor's latch: stop with reason watchdog (unless a stop began
  // before) and go to fault at once, zero torque from then on.
  void obey_watchdog(TimeNs now) {
    if (mode_ == ControlMode::fault) return;
    trace_.event(now, TraceEvent::watchdog_expired, 0);
    stop(now, SafeStopReason::watchdog);
    set_mode(now, ControlMode::fault);
  }

  void stop(TimeNs now, SafeStopReason why) {
    if (stop_reason_ != SafeStopReason::none) return;
    stop_reason_ = why;
    trace_.event(now, TraceEvent::safe_stop, static_cast<std::int64_t>(why));
    bus_.request(reaction_to(why));
    const bool nothing_enabled = why == SafeStopReason::bring_up_failed || why == SafeStopReason::invalid_configuration;
    if (mode_ != ControlMode::fault) set_mode(now, nothing_enabled ? ControlMode::fault : ControlMode::stopping);
  }

  void set_mode(TimeNs now, ControlMode m) {
    if (m == mode_) return;
    mode_ = m;
    mode_since_ = now;
    trace_.event(now, TraceEvent::mode_change, static_cast<std::int64_t>(m));
  }

  Bus& bus_;
  Controller& controller_;
  TraceSink& trace_;
  Config config_;
  Watchdog own_watchdog_;
  Watchdog& watchdog_;
  bool config_valid_;
  Vec<Scalar, N> command_ = Vec<Scalar, N>::Zero();
  Vec<Scalar, N> sent_ = Vec<Scalar, N>::Zero();  // the last command written (the envelope's rate reference)
  JointSample<Scalar, N> last_sample_{};
  StepStatus last_status_ = StepStatus::ok;
  Scalar last_conditioning_ = Scalar(1);
  SafeStopReason stop_reason_ = SafeStopReason::none;
  ControlMode mode_ = ControlMode::bringing_up;
  TimeNs mode_since_ = 0;
  int missed_ = 0;
  // What the drives held since the controller's last step (see step()).
  static constexpr TimeNs kNever = -1;
  Vec<Scalar, N> last_step_torque_ = Vec<Scalar, N>::Zero();  // the controller's last torque (held on a miss)
  Vec<Scalar, N> held_torque_ = Vec<Scalar, N>::Zero();
  Vec<Scalar, N> written_before_ = Vec<Scalar, N>::Zero();  // actuation_delay 1: acts from the next cycle
  TimeNs held_since_ = kNever;
  Vec<Scalar, N> held_integral_ = Vec<Scalar, N>::Zero();  // sum of torque x periods held
  Scalar held_periods_ = Scalar(0);
  TimeNs last_step_stamp_ = 0;
  bool stepped_ = false;
};

}  // namespace osftde::hal
