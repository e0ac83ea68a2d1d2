// The control task's monitor on Linux: a thread of its own that checks the
// control task's progress every `poll` on the monotonic clock
// (hal::StallMonitor) and, when it stalls beyond the timeout, latches the
// stop and calls `on_stall(now)` once from this thread: the caller's own safe
// stop, which must not touch anything the control thread uses (the firmware
// sends NMT frames through a CAN socket of the monitor's own). Then the
// thread ends. With fifo_priority > 0 it asks for SCHED_FIFO at that priority
// (above the control thread's, so a control thread spinning at real-time
// priority does not starve it); refused (no CAP_SYS_NICE) it runs as it is
// and says so in priority_granted().
#pragma once

#include <pthread.h>
#include <sched.h>

#include <atomic>

#include "osftde/hal/control_monitor.hpp"
#include "osftde/hal/linux/posix_clock.hpp"

namespace osftde::hal {

template <typename OnStall>
class MonitorThread {
 public:
  MonitorThread(Watchdog& watchdog, TimeNs timeout, TimeNs poll, OnStall on_stall)
      : monitor_(watchdog, timeout), poll_(poll), on_stall_(on_stall) {}
  MonitorThread(const MonitorThread&) = delete;
  MonitorThread& operator=(const MonitorThread&) = delete;
  ~MonitorThread() { stop(); }

  bool start(int fifo_priority = 0) {
    if (running_) return true;
    quit_.store(false);
    if (pthread_create(&thread_, nullptr, &MonitorThread::entry, this) != 0) return false;
    running_ = true;
    if (fifo_priority > 0) {
      sched_param p{};
      p.sched_priority = fifo_priority;
      priority_granted_ = pthread_setschedparam(thread_, SCHED_FIFO, &p) == 0;
    }
    return true;
  }
  // Ends the thread (a run that ends normally must stop its monitor before
  // the control task stops kicking). After stop(), monitor() may be read.
  void stop() {
    if (!running_) return;
    quit_.store(true);
    pthread_join(thread_, nullptr);
    running_ = false;
  }

  bool fired() const { return fired_.load(std::memory_order_acquire); }
  bool priority_granted() const { return priority_granted_; }
  const StallMonitor& monitor() const { return monitor_; }  // after stop()

 private:
  static void* entry(void* self) {
    static_cast<MonitorThread*>(self)->loop();
    return nullptr;
  }
  void loop() {
    PosixClock clock;
    TimeNs next = clock.now();
    while (!quit_.load(std::memory_order_relaxed)) {
      const TimeNs now = clock.now();
      if (monitor_.check(now)) {
        on_stall_(now);
        fired_.store(true, std::memory_order_release);
        return;
      }
      next += poll_;
      if (next <= now) next = now + poll_;  // fell behind: no burst
      clock.sleep_until(next);
    }
  }

  StallMonitor monitor_;
  TimeNs poll_;
  OnStall on_stall_;
  pthread_t thread_{};
  bool running_ = false;
  bool priority_granted_ = false;
  std::atomic<bool> quit_{false};
  std::atomic<bool> fired_{false};
};

}  // namespace osftde::hal
