// The last word on every torque the firmware sends: per-joint magnitude and
// rate limits, applied by hal::ControlTask after the controller (whose own
// clamp is a second line) and before the bus, to every command of a running
// cycle, a held one included. Required configuration: NaN until stated, and
// a ControlTask whose envelope is not valid does not start (fault
// invalid_configuration before bring-up, nothing enabled).
//
// A stop is not rate limited: zero torque at once (the drives' quick stop
// decelerates the joint; a rate limit would keep the torque on).
#pragma once

#include <cmath>
#include <limits>

#include "osftde/types.hpp"

namespace osftde::hal {

template <typename Scalar, int N>
struct TorqueEnvelope {
  Vec<Scalar, N> limit = Vec<Scalar, N>::Constant(std::numeric_limits<Scalar>::quiet_NaN());       // N m
  Vec<Scalar, N> rate_limit = Vec<Scalar, N>::Constant(std::numeric_limits<Scalar>::quiet_NaN());  // N m / s

  // Every limit stated, finite and positive.
  bool valid() const {
    return all_finite(limit) && all_finite(rate_limit) && (limit.array() > Scalar(0)).all() &&
           (rate_limit.array() > Scalar(0)).all();
  }

  // The command as sent: at most rate_limit * dt away from `previous` (the
  // last torque sent), then within +-limit. A non-finite entry is taken for
  // zero (the bus would reject the whole command otherwise).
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
};

}  // namespace osftde::hal
