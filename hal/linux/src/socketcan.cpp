#include "osftde/hal/linux/socketcan.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

// Which CanStats counters this driver writes: all of them. tx_frames, tx_overflows,
// tx_dropped in send(); rx_frames, rx_timeouts, rx_dropped in receive(); the
// error counters in account_error_frame(); syscall_errors and last_errno
// wherever a system call fails (EMSGSIZE for a read that is not a classic
// frame). vcan itself never causes the error counters, tx_overflows or
// tx_dropped: it has no controller and no queue (tests/hil/README.md; a qdisc
// can add a queue, tests/hil/throttled.sh); a real controller does.

namespace osftde::hal {

namespace {

// The error classes subscribed to. Not CAN_ERR_LOSTARB: losing arbitration is
// normal operation on a shared bus, and no counter is kept for it.
constexpr can_err_mask_t kErrorClasses = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX |
                                         CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;

// Every filter also compares CAN_EFF_FLAG (the frame's must be clear): 29-bit
// frames never pass. CAN_RTR_FLAG is not compared: remote frames of a matching
// id pass.
can_filter kernel_filter(std::uint32_t id, std::uint32_t mask) {
  can_filter f{};
  f.can_id = id & CAN_SFF_MASK;
  f.can_mask = (mask & CAN_SFF_MASK) | CAN_EFF_FLAG;
  return f;
}

bool passes(const can_filter* filters, std::size_t count, canid_t id) {
  for (std::size_t i = 0; i < count; ++i) {
    if ((id & filters[i].can_mask) == (filters[i].can_id & filters[i].can_mask)) return true;
  }
  return false;
}

TimeNs to_ns(const timespec& ts) { return static_cast<TimeNs>(ts.tv_sec) * kNsPerS + ts.tv_nsec; }

timespec to_timespec(TimeNs ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(ns % kNsPerS);
  return ts;
}

enum class Wait : std::uint8_t { ready, deadline, failed };

}  // namespace

CanErrorEvents decode_error_frame(canid_t id, const std::uint8_t* data, std::uint8_t dlc) {
  CanErrorEvents ev;
  if ((id & CAN_ERR_FLAG) == 0) return ev;
  ev.is_error_frame = true;
  std::uint8_t d[CAN_ERR_DLC] = {};
  if (data != nullptr) std::memcpy(d, data, std::min<std::size_t>(dlc, CAN_ERR_DLC));

  ev.tx_timeout = (id & CAN_ERR_TX_TIMEOUT) != 0;
  ev.lost_arbitration = (id & CAN_ERR_LOSTARB) != 0;
  ev.no_ack = (id & CAN_ERR_ACK) != 0;
  ev.bus_error = (id & CAN_ERR_BUSERROR) != 0;
  ev.restarted = (id & CAN_ERR_RESTARTED) != 0;
  // After a restart the controller is error active (its counters are reset);
  // an explicit state report in the same frame takes precedence.
  if (ev.restarted) {
    ev.reports_state = true;
    ev.state = CanBusState::error_active;
  }
  if ((id & CAN_ERR_CRTL) != 0) {
    const std::uint8_t c = d[1];
    ev.rx_overflow = (c & CAN_ERR_CRTL_RX_OVERFLOW) != 0;
    ev.tx_overflow = (c & CAN_ERR_CRTL_TX_OVERFLOW) != 0;
    // The kernel's can_change_state() reports the new state, up or down: the
    // worse of tx and rx, CAN_ERR_CRTL_ACTIVE for a return to error active.
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      ev.reports_state = true;
      ev.state = CanBusState::error_passive;
    } else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      ev.reports_state = true;
      ev.state = CanBusState::error_warning;
    } else if ((c & CAN_ERR_CRTL_ACTIVE) != 0) {
      ev.reports_state = true;
      ev.state = CanBusState::error_active;
    }
    ev.controller_problem = ev.rx_overflow || ev.tx_overflow || c == CAN_ERR_CRTL_UNSPEC;
  }
  if ((id & CAN_ERR_PROT) != 0) {
    ev.protocol_violation = true;
    ev.protocol_type = d[2];
    ev.protocol_location = d[3];
  }
  // A bus error without details is still a protocol error, unless it is the
  // missing ACK (counted as no_ack).
  if (ev.bus_error && !ev.no_ack) ev.protocol_violation = true;
  if ((id & CAN_ERR_TRX) != 0) {
    ev.transceiver = true;
    ev.transceiver_status = d[4];
  }
  if ((id & CAN_ERR_BUSOFF) != 0) {
    ev.reports_state = true;
    ev.state = CanBusState::bus_off;
  }
  if ((id & CAN_ERR_CNT) != 0) {
    ev.has_error_counters = true;
    ev.tx_error_counter = d[6];
    ev.rx_error_counter = d[7];
  }
  return ev;
}

CanStateChange account_error_frame(const CanErrorEvents& ev, CanBusState& state, CanStats& stats) {
  if (!ev.is_error_frame) return CanStateChange::none;
  ++stats.error_frames;
  if (ev.no_ack) ++stats.no_ack;
  if (ev.protocol_violation) ++stats.protocol_violations;
  if (ev.controller_problem || ev.tx_timeout || ev.transceiver) ++stats.controller_problems;
  if (ev.restarted) ++stats.restarts;
  if (!ev.reports_state || ev.state == state) return CanStateChange::none;

  const CanBusState before = state;
  state = ev.state;
  switch (state) {
    case CanBusState::error_warning: ++stats.error_warning; break;
    case CanBusState::error_passive: ++stats.error_passive; break;
    case CanBusState::bus_off: ++stats.bus_off; break;
    case CanBusState::error_active: break;
  }
  if (state == CanBusState::bus_off) return CanStateChange::entered_bus_off;
  if (before == CanBusState::bus_off) {
    // A controller that recovers by itself reports its new state, not a restart.
    if (!ev.restarted) ++stats.restarts;
    return CanStateChange::left_bus_off;
  }
  return CanStateChange::other;
}

SocketCanIface::~SocketCanIface() { close(); }

void SocketCanIface::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool SocketCanIface::fail(int err, const char* step, const char* hint) {
  error_code_ = err;
  std::snprintf(error_text_, sizeof error_text_, "%s %s: %s (errno %d)%s%s", step, ifname_, std::strerror(err), err,
                hint != nullptr ? ": " : "", hint != nullptr ? hint : "");
  close();
  return false;
}

bool SocketCanIface::open(const char* ifname) {
  close();
  state_ = CanBusState::error_active;
  stats_ = CanStats{};
  kernel_drops_ = 0;
  error_code_ = 0;
  error_text_[0] = '\0';
  ifname_[0] = '\0';
  static_assert(sizeof ifname_ == IFNAMSIZ);
  if (ifname == nullptr || ifname[0] == '\0' || std::strlen(ifname) >= sizeof ifname_) {
    return fail(EINVAL, "open", "the interface name is empty or longer than 15 characters");
  }
  std::memcpy(ifname_, ifname, std::strlen(ifname) + 1);

  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int err = errno;
    const char* hint = err == EAFNOSUPPORT      ? "this kernel has no CAN support (CONFIG_CAN; modprobe can)"
                       : err == EPROTONOSUPPORT ? "this kernel has no raw CAN sockets (modprobe can_raw)"
                                                : nullptr;
    return fail(err, "socket(PF_CAN, SOCK_RAW, CAN_RAW) for", hint);
  }

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, ifname_, sizeof ifname_);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
    const int err = errno;
    return fail(err, "SIOCGIFINDEX", err == ENODEV ? "no such interface (ip link add dev vcan0 type vcan?)" : nullptr);
  }
  const int ifindex = ifr.ifr_ifindex;
  if (::ioctl(fd_, SIOCGIFHWADDR, &ifr) < 0) return fail(errno, "SIOCGIFHWADDR", nullptr);
  if (ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) return fail(EPROTOTYPE, "open", "not a CAN interface");
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) < 0) return fail(errno, "SIOCGIFFLAGS", nullptr);
  if ((ifr.ifr_flags & IFF_UP) == 0) return fail(ENETDOWN, "open", "the interface is down (ip link set <if> up)");

  // Filters before bind, so no frame of the default (receive everything)
  // filter is ever queued.
  filters_[0] = kernel_filter(0, 0);
  filter_count_ = 1;
  recheck_filters_ = false;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters_, sizeof(can_filter)) < 0) {
    return fail(errno, "CAN_RAW_FILTER on", nullptr);
  }
  const can_err_mask_t err_mask = kErrorClasses;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
    return fail(errno, "CAN_RAW_ERR_FILTER on", nullptr);
  }
  const int on = 1;
  if (::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0) return fail(errno, "SO_RXQ_OVFL on", nullptr);
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) {
    return fail(errno, "SO_TIMESTAMPNS on", nullptr);
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) return fail(errno, "bind to", nullptr);
  sample_clock_offset();
  return true;
}

TimeNs SocketCanIface::now() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return to_ns(ts);
}

void SocketCanIface::sample_clock_offset() {
  // The wall clock read on both sides of the monotonic one: the midpoint is
  // within half the (sub-microsecond) reading time of the true offset.
  timespec before{}, mono{}, after{};
  clock_gettime(CLOCK_REALTIME, &before);
  clock_gettime(CLOCK_MONOTONIC, &mono);
  clock_gettime(CLOCK_REALTIME, &after);
  const TimeNs real = to_ns(before) + (to_ns(after) - to_ns(before)) / 2;
  realtime_to_monotonic_ = to_ns(mono) - real;
}

TimeNs SocketCanIface::to_monotonic(const timespec& realtime) const { return to_ns(realtime) + realtime_to_monotonic_; }

void SocketCanIface::record_syscall_error(int err) {
  ++stats_.syscall_errors;
  stats_.last_errno = err;
}

namespace {

// Waits for `events` on fd until the deadline; EINTR resumed with the
// remaining time.
Wait wait_for(int fd, short events, TimeNs deadline, const SocketCanIface& clock, int& err) {
  for (;;) {
    const TimeNs remaining = deadline - clock.now();
    if (remaining <= 0) return Wait::deadline;
    const timespec ts = to_timespec(remaining);
    pollfd p{fd, events, 0};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r > 0) return Wait::ready;  // or POLLERR: the next call reports it
    if (r < 0 && errno != EINTR) {
      err = errno;
      return Wait::failed;
    }
  }
}

// Sleeps until `until` (the pause after ENOBUFS); EINTR resumed.
void pause_until(TimeNs until) {
  const timespec ts = to_timespec(until);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

CanResult SocketCanIface::send(const CanFrame& frame, TimeNs deadline) {
  if (fd_ < 0) {
    record_syscall_error(EBADF);
    return CanResult::error;
  }
  // A frame this interface cannot carry is refused as the caller's error;
  // nothing is counted.
  if (frame.id > CAN_SFF_MASK || frame.dlc > CAN_MAX_DLEN) return CanResult::error;
  // A bus-off controller sends nothing; the kernel would drop the frame.
  if (state_ == CanBusState::bus_off) return CanResult::bus_off;

  can_frame cf{};
  cf.can_id = frame.id | (frame.rtr ? CAN_RTR_FLAG : 0U);
  cf.len = frame.dlc;
  std::memcpy(cf.data, frame.data.data(), frame.dlc);
  for (;;) {
    const ssize_t n = ::send(fd_, &cf, sizeof cf, MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(sizeof cf)) {
      ++stats_.tx_frames;
      return CanResult::ok;
    }
    const int err = n < 0 ? errno : EMSGSIZE;
    if (err == EINTR) continue;
    if (err != ENOBUFS && err != EAGAIN && err != EWOULDBLOCK) {
      record_syscall_error(err);
      return CanResult::error;
    }
    // The device queue (ENOBUFS) or the socket's send buffer (EAGAIN) is full.
    ++stats_.tx_overflows;
    const TimeNs t = now();
    if (t >= deadline) {
      ++stats_.tx_dropped;
      return CanResult::tx_overflow;
    }
    if (err == ENOBUFS) {
      pause_until(std::min(deadline, t + kTxRetryPause));
    } else {
      int poll_err = 0;
      if (wait_for(fd_, POLLOUT, deadline, *this, poll_err) == Wait::failed) {
        record_syscall_error(poll_err);
        return CanResult::error;
      }
    }
  }
}

CanResult SocketCanIface::receive(CanFrame& out, TimeNs deadline) {
  if (fd_ < 0) {
    record_syscall_error(EBADF);
    return CanResult::error;
  }
  for (;;) {
    can_frame cf{};
    iovec iov{&cf, sizeof cf};
    // Room for the two control messages asked for: the stamp and the drop count.
    alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;

    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (err != EAGAIN && err != EWOULDBLOCK) {
        record_syscall_error(err);
        return CanResult::error;
      }
      // The queue is empty: whatever comes next passed the current filters.
      recheck_filters_ = false;
      sample_clock_offset();
      int poll_err = 0;
      const Wait w = wait_for(fd_, POLLIN, deadline, *this, poll_err);
      if (w == Wait::failed) {
        record_syscall_error(poll_err);
        return CanResult::error;
      }
      if (w == Wait::deadline) {
        ++stats_.rx_timeouts;
        return state_ == CanBusState::bus_off ? CanResult::bus_off : CanResult::timeout;
      }
      continue;
    }
    if (n != static_cast<ssize_t>(sizeof cf) || (msg.msg_flags & MSG_TRUNC) != 0) {
      // Not a classic CAN frame (CAN FD is not enabled on this socket).
      record_syscall_error(EMSGSIZE);
      continue;
    }

    TimeNs stamp = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        stamp = to_monotonic(ts);
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        stats_.rx_dropped += static_cast<std::uint32_t>(drops - kernel_drops_);  // the kernel's count wraps
        kernel_drops_ = drops;
      }
    }

    if ((cf.can_id & CAN_ERR_FLAG) != 0) {
      const CanErrorEvents ev = decode_error_frame(cf.can_id, cf.data, cf.len);
      if (account_error_frame(ev, state_, stats_) == CanStateChange::entered_bus_off) return CanResult::bus_off;
      continue;
    }
    // Queued under filters replaced since: not wanted any more.
    if (recheck_filters_ && !passes(filters_, filter_count_, cf.can_id)) continue;
    // The filters reject 29-bit frames; one can only come from a filter the
    // kernel did not apply. Counted as dropped (CanStats has no other place).
    if ((cf.can_id & CAN_EFF_FLAG) != 0) {
      ++stats_.rx_dropped;
      continue;
    }

    out.id = cf.can_id & CAN_SFF_MASK;
    out.rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
    out.dlc = std::min<std::uint8_t>(cf.len, CAN_MAX_DLEN);
    out.data.fill(0);
    std::memcpy(out.data.data(), cf.data, out.dlc);
    out.stamp = stamp;
    ++stats_.rx_frames;
    return CanResult::ok;
  }
}

bool SocketCanIface::set_filters(const CanFilter* filters, std::size_t count) {
  if (fd_ < 0 || count > kMaxFilters || (count > 0 && filters == nullptr)) return false;
  can_filter next[kMaxFilters];
  for (std::size_t i = 0; i < count; ++i) next[i] = kernel_filter(filters[i].id, filters[i].mask);
  // No filter at all (optlen 0) makes the kernel pass no data frame.
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, count > 0 ? next : nullptr,
                   static_cast<socklen_t>(count * sizeof(can_filter))) < 0) {
    record_syscall_error(errno);
    return false;
  }
  std::copy(next, next + count, filters_);
  filter_count_ = count;
  // Frames already queued passed the old filters: receive() checks them
  // against the new ones until the queue has been empty once.
  recheck_filters_ = true;
  return true;
}

}  // namespace osftde::hal
