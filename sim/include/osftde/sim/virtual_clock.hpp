// Simulated time for the loop: sleep_until jumps, nothing waits. Tests move
// time forward inside tasks (advance) to model compute cost, and can add a
// fixed wake-up latency to model a late scheduler.
#pragma once

#include "osftde/hal/time.hpp"

namespace osftde::sim {

class VirtualClock {
 public:
  explicit VirtualClock(hal::TimeNs start = 0, hal::TimeNs wake_latency = 0)
      : now_(start), wake_latency_(wake_latency) {}
  hal::TimeNs now() const { return now_; }
  void sleep_until(hal::TimeNs t) {
    if (t > now_) now_ = t + wake_latency_;
  }
  void advance(hal::TimeNs d) { now_ += d; }

 private:
  hal::TimeNs now_;
  hal::TimeNs wake_latency_;
};

}  // namespace osftde::sim
