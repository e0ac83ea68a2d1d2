// Time as the firmware sees it: signed 64-bit nanoseconds of a monotonic clock.
//
// A Clock, as the loop uses it (no virtual calls on the hot path):
//   TimeNs now();                     monotonic time
//   void sleep_until(TimeNs t);       absolute-time sleep; returns at or after t
// PosixClock (linux/posix_clock.hpp) is the Linux one; sim/ has a virtual clock.
#pragma once

#include <cstdint>

namespace osftde::hal {

using TimeNs = std::int64_t;

constexpr TimeNs kNsPerUs = 1000;
constexpr TimeNs kNsPerMs = 1000 * kNsPerUs;
constexpr TimeNs kNsPerS = 1000 * kNsPerMs;

}  // namespace osftde::hal
