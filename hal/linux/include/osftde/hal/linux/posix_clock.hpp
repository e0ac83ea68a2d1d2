// Linux monotonic clock with absolute-time sleep (clock_nanosleep with
// TIMER_ABSTIME: no drift from relative sleeps, EINTR resumed).
#pragma once

#include <cerrno>
#include <ctime>

#include "osftde/hal/time.hpp"

namespace osftde::hal {

class PosixClock {
 public:
  TimeNs now() const {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<TimeNs>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
  }
  void sleep_until(TimeNs t) const {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(t / kNsPerS);
    ts.tv_nsec = static_cast<long>(t % kNsPerS);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
};

}  // namespace osftde::hal
