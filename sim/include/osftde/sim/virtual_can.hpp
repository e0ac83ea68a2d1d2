// An in-memory CAN bus for unit tests (lely-core's way: a fake bus, virtual
// time, no threads, no kernel): up to kMaxEndpoints endpoints, each a
// hal::CanIface. send() delivers the frame, in FIFO order, to the receive ring
// of every OTHER open endpoint whose filters accept it (SocketCAN does not loop
// a socket's own frames back either); a full ring drops the frame and counts
// it in that endpoint's rx_dropped. Nothing is allocated: rings and filters
// are fixed arrays.
//
// Time is a virtual clock: now() of every endpoint, advanced by the test
// (advance(), set_now()); the bus's own, or a sim::VirtualClock shared by the
// buses of a group. receive() never waits: on an empty ring it
// first calls the endpoint's idle hook, if one is set (a test lets the drive
// emulator run there), then returns the frame that arrived meanwhile, or
// timeout. A receive() that returns timeout does not move the clock unless
// its endpoint was told to (set_advance_on_timeout: the clock jumps to the
// deadline, as if the call had waited for it, so a client that loops until
// its deadline terminates).
//
// Header-only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "osftde/hal/can/can_iface.hpp"
#include "osftde/sim/virtual_clock.hpp"

namespace osftde::sim {

class VirtualCanBus {
 public:
  static constexpr int kMaxEndpoints = 8;
  static constexpr std::size_t kRingCapacity = 256;  // frames per endpoint
  // Called by receive() on an empty ring: `context` as set, `deadline` the
  // receive's deadline.
  using IdleHook = void (*)(void* context, hal::TimeNs deadline);

  class Endpoint final : public hal::CanIface {
   public:
    hal::CanResult send(const hal::CanFrame& frame, hal::TimeNs /*deadline*/) override {
      if (bus_off_) return hal::CanResult::bus_off;
      if (frame.dlc > 8 || frame.id > 0x7FF) {
        ++stats_.syscall_errors;  // the kernel refuses such a frame with EINVAL
        return hal::CanResult::error;
      }
      ++stats_.tx_frames;
      bus_->deliver(*this, frame);
      return hal::CanResult::ok;
    }

    hal::CanResult receive(hal::CanFrame& out, hal::TimeNs deadline) override {
      if (bus_off_) return hal::CanResult::bus_off;
      if (count_ == 0 && hook_ != nullptr) hook_(hook_context_, deadline);
      if (count_ == 0) {
        ++stats_.rx_timeouts;
        if (advance_on_timeout_) bus_->clock_->sleep_until(deadline);
        return hal::CanResult::timeout;
      }
      out = ring_[head_];
      head_ = (head_ + 1) % kRingCapacity;
      --count_;
      ++stats_.rx_frames;
      return hal::CanResult::ok;
    }

    bool set_filters(const hal::CanFilter* filters, std::size_t count) override {
      if (count > kMaxFilters) return false;
      for (std::size_t i = 0; i < count; ++i) filters_[i] = filters[i];
      filter_count_ = count;
      accept_all_ = false;
      return true;
    }

    hal::CanBusState state() const override { return bus_off_ ? hal::CanBusState::bus_off : hal::CanBusState::error_active; }
    const hal::CanStats& stats() const override { return stats_; }
    hal::TimeNs now() const override { return bus_->clock_->now(); }

    void set_idle_hook(IdleHook hook, void* context) {
      hook_ = hook;
      hook_context_ = context;
    }
    // On: a receive() that times out moves the bus clock to its deadline, as
    // if it had waited (for a client that loops until its deadline).
    void set_advance_on_timeout(bool on) { advance_on_timeout_ = on; }
    // A test's bus-off: send() and receive() return bus_off, nothing is delivered here.
    void set_bus_off(bool on) {
      if (on && !bus_off_) ++stats_.bus_off;
      if (!on && bus_off_) ++stats_.restarts;
      bus_off_ = on;
    }
    std::size_t pending() const { return count_; }
    bool is_open() const { return open_; }

   private:
    friend class VirtualCanBus;
    bool accepts(const hal::CanFrame& f) const {
      if (accept_all_) return true;
      for (std::size_t i = 0; i < filter_count_; ++i)
        if ((f.id & filters_[i].mask) == (filters_[i].id & filters_[i].mask)) return true;
      return false;
    }
    void push(const hal::CanFrame& f) {
      if (count_ == kRingCapacity) {
        ++stats_.rx_dropped;
        return;
      }
      ring_[(head_ + count_) % kRingCapacity] = f;
      ++count_;
    }

    VirtualCanBus* bus_ = nullptr;
    bool open_ = false;
    bool bus_off_ = false;
    bool advance_on_timeout_ = false;
    std::array<hal::CanFrame, kRingCapacity> ring_{};
    std::size_t head_ = 0, count_ = 0;
    std::array<hal::CanFilter, kMaxFilters> filters_{};
    std::size_t filter_count_ = 0;
    bool accept_all_ = true;  // as a SocketCAN socket before set_filters()
    hal::CanStats stats_{};
    IdleHook hook_ = nullptr;
    void* hook_context_ = nullptr;
  };

  // Its own clock, starting at `start`.
  explicit VirtualCanBus(hal::TimeNs start = 0) : own_clock_(start), clock_(&own_clock_) {
    for (auto& e : endpoints_) e.bus_ = this;
  }
  // The clock of a bus group (outlives the bus).
  explicit VirtualCanBus(VirtualClock& shared) : clock_(&shared) {
    for (auto& e : endpoints_) e.bus_ = this;
  }
  VirtualCanBus(const VirtualCanBus&) = delete;
  VirtualCanBus& operator=(const VirtualCanBus&) = delete;

  // The next unused endpoint, now attached to the bus; nullptr when all are in use.
  Endpoint* open() {
    for (auto& e : endpoints_)
      if (!e.open_) {
        e.open_ = true;
        return &e;
      }
    return nullptr;
  }

  hal::TimeNs now() const { return clock_->now(); }
  void advance(hal::TimeNs d) { clock_->advance(d); }
  void set_now(hal::TimeNs t) { clock_->advance(t - clock_->now()); }
  std::uint64_t frames_sent() const { return frames_sent_; }

 private:
  void deliver(const Endpoint& from, hal::CanFrame f) {
    ++frames_sent_;
    f.stamp = clock_->now();
    for (auto& e : endpoints_)
      if (e.open_ && &e != &from && !e.bus_off_ && e.accepts(f)) e.push(f);
  }

  std::array<Endpoint, kMaxEndpoints> endpoints_{};
  VirtualClock own_clock_{};
  VirtualClock* clock_ = nullptr;
  std::uint64_t frames_sent_ = 0;
};

}  // namespace osftde::sim
