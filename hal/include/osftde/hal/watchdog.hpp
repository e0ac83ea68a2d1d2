// Software watchdog: the control task kicks it every cycle; the supervision
// task checks it. Expiry means the control task stopped running on time.
#pragma once

#include "osftde/hal/time.hpp"

namespace osftde::hal {

class Watchdog {
 public:
  explicit Watchdog(TimeNs timeout) : timeout_(timeout) {}
  void kick(TimeNs now) {
    last_kick_ = now;
    armed_ = true;
  }
  bool expired(TimeNs now) const { return armed_ && now - last_kick_ > timeout_; }
  TimeNs timeout() const { return timeout_; }

 private:
  TimeNs timeout_;
  TimeNs last_kick_ = 0;
  bool armed_ = false;
};

}  // namespace osftde::hal
