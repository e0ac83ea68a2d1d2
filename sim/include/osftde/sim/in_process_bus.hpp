// The actuator bus implemented in-process over the plant (as ArduPilot's SITL
// is one more board): every read() first advances the plant with the command
// written in the previous cycle (so a command is applied one cycle after it
// was computed, as a drive latches it at the next sync), then samples what the
// drives would measure. It advances one control period, or as many as have
// passed between the last two sync() releases: ticks the loop skipped after an
// overrun pass for the plant too, with the last command held, as real drives
// hold it.
//
// The flange's force/torque sensor, where the plant has one (its Config's
// force_sensor), is sampled with the joints into JointSample::wrench.
//
// Fault injection for tests: drop_samples() makes the drives stop answering
// (read() returns timeout, the plant keeps the last command for that period);
// set_fault_bits() makes them report a fault; lose_link() makes them report
// a lost link (a heartbeat timed out, the bus off).
//
// Its lifecycle is immediate: bring-up and enabling are done when asked; a
// quick stop, a disable or a shutdown can only mean zero torque here (there
// is no drive to decelerate the joint or brake it), and the drives count as
// stopped at once.
#pragma once

#include <algorithm>
#include <cmath>

#include "osftde/hal/actuator_bus.hpp"
#include "osftde/sim/planar_plant.hpp"

namespace osftde::sim {

template <typename Scalar, int N, typename Plant = PlanarPlant<Scalar, N>>
class InProcessBus {
 public:
  static_assert(Plant::N == N, "the bus carries as many joints as the plant has");
  using value_type = Scalar;
  static constexpr int joints = N;
  explicit InProcessBus(Plant& plant) : plant_(plant) {}

  hal::BringUp bring_up(hal::TimeNs) { return hal::BringUp::done; }
  void request(hal::DriveRequest r) {
    enabled_ = r == hal::DriveRequest::enable;
    if (!enabled_) pending_.setZero();
  }
  hal::DriveSummary drives() const {
    hal::DriveSummary d;
    d.all_enabled = enabled_;
    d.all_stopped = !enabled_;
    d.any_fault = fault_bits_ != 0;
    d.link_lost = link_lost_;
    return d;
  }
  void sync(hal::TimeNs release) {
    if (synced_) {
      const double periods = static_cast<double>(release - last_release_) / (static_cast<double>(plant_.config().period) * 1e9);
      periods_ = std::max(1, static_cast<int>(std::lround(periods)));
    }
    synced_ = true;
    last_release_ = release;
  }
  void poll(hal::TimeNs) {}
  hal::TimeNs now() const { return 0; }  // collect() never waits
  hal::BusResult collect(hal::JointSample<Scalar, N>& out, hal::TimeNs) { return read(out); }

  hal::BusResult read(hal::JointSample<Scalar, N>& out) {
    if (started_)
      for (int k = 0; k < periods_; ++k) plant_.step(pending_);
    started_ = true;
    periods_ = 1;
    ++stats_.reads;
    out.stamp = static_cast<hal::TimeNs>(std::llround(plant_.time() * 1e9));
    out.fault_bits = fault_bits_;
    if (dropping_) {
      ++stats_.timeouts;
      out.valid = false;
      out.wrench.valid = false;
      return hal::BusResult::timeout;
    }
    out.joints = plant_.measure();
    out.wrench = plant_.measure_wrench();  // invalid unless the plant has a force/torque sensor
    out.valid = true;
    for (auto& j : out.joint) j = {true, 0, out.stamp};
    return fault_bits_ ? hal::BusResult::fault : hal::BusResult::ok;
  }

  hal::BusResult write(const Vec<Scalar, N>& torque) {
    ++stats_.writes;
    if (!enabled_) {
      pending_.setZero();
      return hal::BusResult::ok;
    }
    if (!torque.allFinite()) {
      ++stats_.rejected_commands;
      pending_.setZero();
      return hal::BusResult::rejected;
    }
    pending_ = torque;
    return hal::BusResult::ok;
  }

  const hal::BusStats& stats() const { return stats_; }
  // The torque the plant will hold over the coming period.
  const Vec<Scalar, N>& pending_torque() const { return pending_; }

  void drop_samples(bool on) { dropping_ = on; }
  void set_fault_bits(std::uint32_t bits) { fault_bits_ = bits; }
  void lose_link(bool on) { link_lost_ = on; }

 private:
  Plant& plant_;
  Vec<Scalar, N> pending_ = Vec<Scalar, N>::Zero();
  hal::BusStats stats_{};
  bool started_ = false;
  bool enabled_ = true;  // in-process drives are on until asked to stop
  bool dropping_ = false;
  bool link_lost_ = false;
  bool synced_ = false;
  hal::TimeNs last_release_ = 0;
  int periods_ = 1;  // control periods to advance at the next read()
  std::uint32_t fault_bits_ = 0;
};

}  // namespace osftde::sim
