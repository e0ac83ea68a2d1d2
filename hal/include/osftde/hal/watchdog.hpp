// The control task's watchdog: what the control task shares with a monitor
// that keeps running when the control task stalls (control_monitor.hpp; on
// Linux a thread, hal/linux/monitor_thread.hpp; on bare metal a timer
// interrupt). Lock-free both ways, so neither side ever blocks the other:
//
//   control task, every cycle:  kick()        (one writer: load + store, no RMW)
//                               tripped()     a latched stop it obeys from then on
//   monitor, periodically:      kicks()       progress seen since the last check
//                               trip()        latch the stop (and command it itself)
//
// The kick is a count, not a time: the control task may run on a virtual
// clock (lock-step HIL, simulation) while the monitor watches wall time. 32
// bits, so that it is lock-free on a 32-bit MCU too (a wrap after 2^32 cycles
// is still a change).
#pragma once

#include <atomic>
#include <cstdint>

namespace osftde::hal {

class Watchdog {
 public:
  Watchdog() = default;
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  void kick() { kicks_.store(kicks_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }
  std::uint32_t kicks() const { return kicks_.load(std::memory_order_acquire); }
  void trip() { tripped_.store(true, std::memory_order_release); }
  bool tripped() const { return tripped_.load(std::memory_order_acquire); }

 private:
  static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "the kick count must be lock-free");
  static_assert(std::atomic<bool>::is_always_lock_free, "the stop latch must be lock-free");
  std::atomic<std::uint32_t> kicks_{0};
  std::atomic<bool> tripped_{false};
};

}  // namespace osftde::hal
