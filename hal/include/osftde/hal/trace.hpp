// Trace sink for timing and events: a slow edge, so a plain interface.
// RingTrace keeps the last Capacity events without allocating.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "osftde/hal/time.hpp"

namespace osftde::hal {

enum class TraceEvent : std::uint8_t {
  overrun,          // a tick was missed; value = ticks skipped
  budget_breach,    // a task ran over its budget; value = task index
  controller_fault, // value = StepStatus
  bus_error,        // value = BusResult
  watchdog_expired,
  safe_stop,        // value = SafeStopReason
  mode_change,      // value = ControlMode entered
};

class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void event(TimeNs t, TraceEvent e, std::int64_t value) = 0;
};

class NullTrace final : public TraceSink {
 public:
  void event(TimeNs, TraceEvent, std::int64_t) override {}
};

template <std::size_t Capacity>
class RingTrace final : public TraceSink {
 public:
  struct Entry {
    TimeNs t;
    TraceEvent e;
    std::int64_t value;
  };
  void event(TimeNs t, TraceEvent e, std::int64_t value) override {
    entries_[head_ % Capacity] = {t, e, value};
    ++head_;
  }
  std::size_t size() const { return head_ < Capacity ? head_ : Capacity; }
  std::size_t total() const { return head_; }
  // i = 0 is the oldest kept entry.
  const Entry& at(std::size_t i) const { return entries_[(head_ - size() + i) % Capacity]; }
  std::size_t count(TraceEvent e) const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < size(); ++i) n += at(i).e == e;
    return n;
  }

 private:
  std::array<Entry, Capacity> entries_{};
  std::size_t head_ = 0;
};

}  // namespace osftde::hal
