// The check that the control task is making progress, from outside it: call
// check(now) periodically from a context that keeps running when the control
// task stalls (a thread of higher priority, hal/linux/monitor_thread.hpp; a
// timer interrupt on bare metal). Portable: no OS header, no allocation, no
// lock; `now` is the monitor's own clock.
//
// Progress is a change of the watchdog's kick count. The monitor notes the
// time at which it last saw a change; once `timeout` passes without one, it
// latches the stop (Watchdog::trip) and check() returns true, once. The
// caller then commands the safe stop itself (over CANopen: an NMT command
// that takes the drives out of operational, so that no torque the control
// task may still write when it wakes is acted on); the control task obeys
// the latch in its next cycle (ControlTask: reason watchdog, zero torque).
//
// Bound: with the check called every `poll` (or more often), the stop is
// latched at most timeout + 2 poll after the control task's last kick (the
// change is seen up to one poll late, the expiry up to one poll late).
// Before the first kick the monitor is not armed (start-up work before the
// loop is not a stall).
#pragma once

#include <cstdint>

#include "osftde/hal/time.hpp"
#include "osftde/hal/watchdog.hpp"

namespace osftde::hal {

class StallMonitor {
 public:
  StallMonitor(Watchdog& watchdog, TimeNs timeout) : watchdog_(watchdog), timeout_(timeout) {}

  bool check(TimeNs now) {
    if (fired_) return false;
    const std::uint32_t k = watchdog_.kicks();
    if (!armed_ || k != last_kicks_) {
      if (k == 0) return false;  // the control task has not run yet
      armed_ = true;
      last_kicks_ = k;
      last_progress_ = now;
      return false;
    }
    if (now - last_progress_ <= timeout_) return false;
    watchdog_.trip();
    fired_ = true;
    fired_at_ = now;
    return true;
  }

  bool fired() const { return fired_; }
  TimeNs fired_at() const { return fired_at_; }            // the monitor's clock
  TimeNs last_progress() const { return last_progress_; }  // when it last saw a kick
  TimeNs timeout() const { return timeout_; }

 private:
  Watchdog& watchdog_;
  TimeNs timeout_;
  bool armed_ = false;
  bool fired_ = false;
  std::uint32_t last_kicks_ = 0;
  TimeNs last_progress_ = 0;
  TimeNs fired_at_ = 0;
};

}  // namespace osftde::hal
