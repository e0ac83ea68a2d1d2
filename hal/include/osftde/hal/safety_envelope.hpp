// The last word on every torque the firmware sends, and the joint range it
// keeps the arm in. Applied by hal::ControlTask to every command of a running
// cycle, after the controller (whose own clamp is a second line) and before
// the bus:
//
//   1. the joint-limit shield (shield()), on the cycle's sample: within
//      `position_margin` of a position limit, or above `velocity_margin` of a
//      velocity limit, the part of the command that drives the joint further
//      towards the limit is faded out and a braking torque faded in, each by
//      a smoothstep of how deep the joint is in the zone: 0 at the zone's
//      edge (the command passes bit for bit), 1 at the limit (no torque
//      towards it is left, `barrier` x the torque limit pushes back). It acts
//      on the torque the tasks produce, after them, so it has the top priority
//      and cannot make the task hierarchy infeasible: a task that wants the
//      joint beyond its range simply is not achieved along that direction.
//      The time-delay estimate is told the torque applied (StepInterval), so
//      it does not wind up against the shield;
//   2. the torque rate limit, against the last command sent;
//   3. the torque magnitude limit.
//
// And a supervisor (beyond()): a sample outside the joint range or above a
// velocity limit, the shield notwithstanding (gravity, a collision, a
// controller pushing through the margin), stops the task safely
// (SafeStopReason::joint_position_limit / joint_velocity_limit: the drives'
// quick stop). With a force/torque sensor, beyond_force(): a contact force
// above `force_limit` stops it too (contact_force_limit), whatever law runs:
// a law that does not read the sensor (OSFTDE without it lets the estimate
// absorb the contact force) can press on without bound otherwise.
//
// Required configuration: the robot-specific values are NaN until stated and
// a ControlTask whose envelope is not valid() does not start (fault
// invalid_configuration before bring-up, nothing enabled). A joint without a
// position limit (continuous rotation) states -inf/+inf; a margin of 0 turns
// that joint's shield off (the supervisor still stops at the limit).
//
// A stop is not rate limited: zero torque at once (the drives' quick stop
// decelerates the joint; a rate limit would keep the torque on).
#pragma once

#include <cmath>
#include <limits>

#include "osftde/step_types.hpp"
#include "osftde/types.hpp"

namespace osftde::hal {

// Which limit a sample is beyond (SafetyEnvelope::beyond).
enum class JointLimitCrossing { none = 0, position, velocity };
// The contact force against its limit (SafetyEnvelope::beyond_force).
enum class ForceCrossing { none = 0, over_limit, sensor_lost };

template <typename Scalar, int N>
struct SafetyEnvelope {
  static constexpr Scalar kUnstated = std::numeric_limits<Scalar>::quiet_NaN();
  Vec<Scalar, N> limit = Vec<Scalar, N>::Constant(kUnstated);            // torque [N m]
  Vec<Scalar, N> rate_limit = Vec<Scalar, N>::Constant(kUnstated);       // torque rate [N m / s]
  Vec<Scalar, N> position_min = Vec<Scalar, N>::Constant(kUnstated);     // joint range [rad] (-inf: none)
  Vec<Scalar, N> position_max = Vec<Scalar, N>::Constant(kUnstated);     // [rad] (+inf: none)
  Vec<Scalar, N> velocity_limit = Vec<Scalar, N>::Constant(kUnstated);   // |q-dot| [rad/s]
  Vec<Scalar, N> position_margin = Vec<Scalar, N>::Constant(kUnstated);  // the shield's zone [rad] (0: off)
  Scalar velocity_margin = Scalar(0.8);  // the velocity shield starts at this fraction of velocity_limit
  Scalar barrier = Scalar(0.5);          // the braking torque at a limit, as a fraction of `limit`
  // |f| of the force/torque sensor's reading [N] the supervisor allows. +inf
  // (the default): not monitored, for an arm without a sensor. A stated limit
  // needs the sensor: a sample without a usable reading then stops too.
  Scalar force_limit = std::numeric_limits<Scalar>::infinity();

  // Every limit stated: torques and velocities finite and positive; the range
  // not NaN, min < max, margins finite, >= 0 and leaving the two zones apart;
  // the fractions in (0, 1).
  bool valid() const {
    if (!(velocity_margin > Scalar(0) && velocity_margin < Scalar(1) && barrier > Scalar(0) && barrier <= Scalar(1)))
      return false;
    if (!(force_limit > Scalar(0))) return false;  // NaN, zero or negative
    for (int j = 0; j < N; ++j) {
      const bool torque = std::isfinite(limit(j)) && limit(j) > 0 && std::isfinite(rate_limit(j)) && rate_limit(j) > 0;
      const bool velocity = std::isfinite(velocity_limit(j)) && velocity_limit(j) > 0;
      const bool range = position_min(j) < position_max(j);  // false for a NaN
      const bool margin = std::isfinite(position_margin(j)) && position_margin(j) >= 0 &&
                          !(Scalar(2) * position_margin(j) >= position_max(j) - position_min(j));
      if (!(torque && velocity && range && margin)) return false;
    }
    return true;
  }

  // The supervisor's test: the sample is outside the joint range or above a
  // velocity limit (NaN is the controller's to catch: it is not beyond).
  JointLimitCrossing beyond(const JointMeasurement<Scalar, N>& m) const {
    for (int j = 0; j < N; ++j)
      if (m.q(j) < position_min(j) || m.q(j) > position_max(j)) return JointLimitCrossing::position;
    for (int j = 0; j < N; ++j)
      if (std::fabs(m.qd(j)) > velocity_limit(j)) return JointLimitCrossing::velocity;
    return JointLimitCrossing::none;
  }

  // The contact force: over the stated limit, or no usable reading while one
  // is stated (invalid, or NaN/inf: the sensor is lost); none when no limit is.
  ForceCrossing beyond_force(const WrenchMeasurement<Scalar>& w) const {
    if (!(force_limit < std::numeric_limits<Scalar>::infinity())) return ForceCrossing::none;
    if (!w.valid || !all_finite(w.force)) return ForceCrossing::sensor_lost;
    return w.force.norm() > force_limit ? ForceCrossing::over_limit : ForceCrossing::none;
  }

  // The joint-limit shield (the head of this file). A joint outside every
  // zone gets its command unchanged, bit for bit.
  Vec<Scalar, N> shield(const Vec<Scalar, N>& command, const JointMeasurement<Scalar, N>& m) const {
    Vec<Scalar, N> out = command;
    for (int j = 0; j < N; ++j) {
      const Scalar v_soft = velocity_margin * velocity_limit(j);
      const Scalar v_band = velocity_limit(j) - v_soft;
      Scalar up = smoothstep((m.qd(j) - v_soft) / v_band);     // towards +: the upper limit, or too fast
      Scalar down = smoothstep((-m.qd(j) - v_soft) / v_band);  // towards -
      if (position_margin(j) > Scalar(0)) {
        up = std::fmax(up, smoothstep((m.q(j) - (position_max(j) - position_margin(j))) / position_margin(j)));
        down = std::fmax(down, smoothstep(((position_min(j) + position_margin(j)) - m.q(j)) / position_margin(j)));
      }
      if (!(up > Scalar(0)) && !(down > Scalar(0))) continue;  // outside the zones (or NaN: the controller's)
      const Scalar t = command(j);
      const Scalar pushing_up = t > Scalar(0) ? t : Scalar(0);
      const Scalar pushing_down = t < Scalar(0) ? t : Scalar(0);
      out(j) = t - up * pushing_up - down * pushing_down + barrier * limit(j) * (down - up);
    }
    return out;
  }

  // Rate then magnitude: the command as sent, at most rate_limit * dt away
  // from `previous` (the last torque sent), then within +-limit. A non-finite
  // entry is taken for zero (the bus would reject the whole command otherwise).
  Vec<Scalar, N> apply(const Vec<Scalar, N>& command, const Vec<Scalar, N>& previous, Scalar dt) const {
    Vec<Scalar, N> out;
    for (int j = 0; j < N; ++j) {
      const Scalar wanted = std::isfinite(static_cast<double>(command(j))) ? command(j) : Scalar(0);
      const Scalar step = rate_limit(j) * dt;
      const Scalar rated = std::fmin(std::fmax(wanted, previous(j) - step), previous(j) + step);
      out(j) = std::fmin(std::fmax(rated, -limit(j)), limit(j));
    }
    return out;
  }

  // 3 x^2 - 2 x^3 on [0, 1], 0 below (and for NaN), 1 above: continuous with
  // its slope, so the shield engages without a torque jump.
  static Scalar smoothstep(Scalar x) {
    if (!(x > Scalar(0))) return Scalar(0);
    if (x >= Scalar(1)) return Scalar(1);
    return x * x * (Scalar(3) - Scalar(2) * x);
  }
};

}  // namespace osftde::hal
