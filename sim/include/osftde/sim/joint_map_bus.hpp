// The in-process bus seen through a joint map: what the firmware would see
// over CAN without the bus. Positions and velocities are rounded to encoder
// counts and counts/s, torques to per mille of rated torque and saturated at
// the drive's max torque, by the same functions (hal/canopen/joint_map.hpp)
// the CANopen master and the drive emulator use. A HIL run over vcan and a
// run through this bus are then the same discrete-time system, number for
// number: the HIL tests compare the two. `torque_delay` 1 holds each written
// torque back one cycle, as drive_emulator --rpdo-delay 1 (a real drive
// actuates a synchronous RPDO at the next SYNC).
#pragma once

#include <array>
#include <cmath>

#include "osftde/hal/canopen/joint_map.hpp"
#include "osftde/sim/in_process_bus.hpp"

namespace osftde::sim {

template <typename Inner>
class JointMapBus {
 public:
  using Scalar = typename Inner::value_type;
  static constexpr int N = Inner::joints;

  JointMapBus(Inner& inner, const hal::canopen::JointChannel* channels, int torque_delay = 0)
      : inner_(inner), delay_(torque_delay != 0) {
    for (int i = 0; i < N; ++i) channel_[static_cast<std::size_t>(i)] = channels[i];
  }

  hal::BringUp bring_up(hal::TimeNs now) { return inner_.bring_up(now); }
  void request(hal::DriveRequest r) { inner_.request(r); }
  hal::DriveSummary drives() const { return inner_.drives(); }
  void sync(hal::TimeNs release) { inner_.sync(release); }
  void poll(hal::TimeNs now) { inner_.poll(now); }
  hal::TimeNs now() const { return inner_.now(); }
  const hal::BusStats& stats() const { return inner_.stats(); }

  hal::BusResult collect(hal::JointSample<Scalar, N>& out, hal::TimeNs deadline) {
    const hal::BusResult r = inner_.collect(out, deadline);
    for (int i = 0; i < N; ++i) {
      const auto& c = channel_[static_cast<std::size_t>(i)];
      using namespace hal::canopen;
      out.joints.q(i) = static_cast<Scalar>(joint_position(c, position_counts(c, static_cast<double>(out.joints.q(i)))));
      out.joints.qd(i) = static_cast<Scalar>(joint_velocity(c, velocity_counts(c, static_cast<double>(out.joints.qd(i)))));
    }
    return r;
  }

  hal::BusResult write(const Vec<Scalar, N>& torque) {
    Vec<Scalar, N> applied;
    for (int i = 0; i < N; ++i) {
      const auto& c = channel_[static_cast<std::size_t>(i)];
      if (!std::isfinite(static_cast<double>(torque(i)))) return inner_.write(torque);  // the inner bus rejects it
      applied(i) = static_cast<Scalar>(hal::canopen::joint_torque(c, hal::canopen::torque_per_mille(c, static_cast<double>(torque(i)))));
    }
    if (!delay_) return inner_.write(applied);
    const Vec<Scalar, N> now = pending_;
    pending_ = applied;
    return inner_.write(now);
  }

 private:
  Inner& inner_;
  bool delay_ = false;
  Vec<Scalar, N> pending_ = Vec<Scalar, N>::Zero();  // torque_delay 1: written, acts next cycle
  std::array<hal::canopen::JointChannel, N> channel_{};
};

}  // namespace osftde::sim
