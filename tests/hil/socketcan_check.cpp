// HIL check of SocketCanIface on a virtual CAN interface (vcan): run by the hil
// session (tests/hil/CMakeLists.txt, vcan_run.sh), natively or in the QEMU
// guest. The interface is the first name in OSFTDE_VCAN. vcan delivers each
// frame a socket sends to every other socket on the interface, so two
// SocketCanIface on one vcan see each other's frames, and a raw socket can
// inject frames (29-bit, error frames) the driver must sort out.
//
// Prints what it measured (timeout lateness, stamp age, the burst's fate) as
// "socketcan_check: ..." lines.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "alloc_counter.hpp"
#include "osftde/hal/linux/socketcan.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;
using hal::CanBusState;
using hal::CanFilter;
using hal::CanFrame;
using hal::CanResult;
using hal::kNsPerMs;
using hal::kNsPerUs;
using hal::SocketCanIface;
using hal::TimeNs;

namespace {

// The first interface of OSFTDE_VCAN ("vcan0,vcan1" -> "vcan0"); empty if unset.
const char* vcan_name() {
  static char name[IFNAMSIZ] = {};
  const char* list = std::getenv("OSFTDE_VCAN");
  if (list == nullptr) return name;
  std::size_t n = std::strcspn(list, ",");
  if (n >= sizeof name) n = sizeof name - 1;
  std::memcpy(name, list, n);
  name[n] = '\0';
  return name;
}

// A plain raw socket, to inject what SocketCanIface would never send.
class RawSocket {
 public:
  explicit RawSocket(const char* ifname) {
    fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(if_nametoindex(ifname));
    if (fd_ >= 0 && ::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~RawSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;
  bool ok() const { return fd_ >= 0; }
  bool write(canid_t id, std::uint8_t dlc, const std::uint8_t* data = nullptr) {
    can_frame f{};
    f.can_id = id;
    f.len = dlc;
    if (data != nullptr) std::memcpy(f.data, data, dlc);
    return ::write(fd_, &f, sizeof f) == static_cast<ssize_t>(sizeof f);
  }

 private:
  int fd_ = -1;
};

CanFrame frame(std::uint32_t id, std::uint8_t dlc, std::uint8_t first = 0) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  for (std::uint8_t i = 0; i < dlc; ++i) f.data[i] = static_cast<std::uint8_t>(first + i);
  return f;
}

void open_or_fail(SocketCanIface& can) {
  if (!can.open(vcan_name())) FAIL(can.error_text());
}

// Receives until a frame arrives or `wait` has passed.
CanResult receive_within(SocketCanIface& can, CanFrame& out, TimeNs wait) {
  return can.receive(out, can.now() + wait);
}

// Generous for the QEMU/TCG guest, where a system call costs tens of
// microseconds and the host is shared.
constexpr TimeNs kArrival = 500 * kNsPerMs;

}  // namespace

TEST_GROUP(SocketCanHil) {
  void setup() override {
    if (vcan_name()[0] == '\0') FAIL("OSFTDE_VCAN is not set: run this through tests/hil/vcan_run.sh or ctest -L hil");
  }
};

TEST(SocketCanHil, OpenSaysWhatIsWrong) {
  SocketCanIface can;
  CHECK_FALSE(can.open("osftde_none0"));
  std::printf("\nsocketcan_check: open(\"osftde_none0\") -> %s\n", can.error_text());
  CHECK_EQUAL(ENODEV, can.error_code());
  STRCMP_CONTAINS("no such interface", can.error_text());
  CHECK_FALSE(can.is_open());
  // The loopback device exists but is no CAN interface.
  CHECK_FALSE(can.open("lo"));
  STRCMP_CONTAINS("not a CAN interface", can.error_text());
  CHECK_FALSE(can.open("a_name_longer_than_ifnamsiz"));
  CHECK_EQUAL(EINVAL, can.error_code());
  CHECK_TRUE(can.open(vcan_name()));
  CHECK_EQUAL(0, can.error_code());
  // Unopened: every call says error, nothing crashes.
  SocketCanIface closed;
  CanFrame f;
  CHECK_TRUE(closed.send(frame(1, 0), closed.now()) == CanResult::error);
  CHECK_TRUE(closed.receive(f, closed.now()) == CanResult::error);
  CHECK_FALSE(closed.set_filters(nullptr, 0));
}

TEST(SocketCanHil, TwoInterfacesExchangeFramesWithoutAllocating) {
  SocketCanIface a, b;
  open_or_fail(a);
  open_or_fail(b);
  CanFrame got;
  std::size_t allocations = 0;
  {
    test::CountAllocations count;
    CHECK_TRUE(a.send(frame(0x181, 8, 0x10), a.now() + kArrival) == CanResult::ok);
    CHECK_TRUE(receive_within(b, got, kArrival) == CanResult::ok);
    CHECK_EQUAL(0x181u, got.id);
    CHECK_EQUAL(8, got.dlc);
    CHECK_FALSE(got.rtr);
    for (int i = 0; i < 8; ++i) CHECK_EQUAL(0x10 + i, got.data[i]);

    CHECK_TRUE(b.send(frame(0x601, 3, 0x40), b.now() + kArrival) == CanResult::ok);
    CHECK_TRUE(receive_within(a, got, kArrival) == CanResult::ok);
    CHECK_EQUAL(0x601u, got.id);
    CHECK_EQUAL(3, got.dlc);
    CHECK_EQUAL(0x42, got.data[2]);
    CHECK_EQUAL(0, got.data[3]);  // past dlc: zero

    // A remote frame (CiA 301 node guarding) arrives as one.
    CanFrame rtr = frame(0x705, 1);
    rtr.rtr = true;
    CHECK_TRUE(a.send(rtr, a.now() + kArrival) == CanResult::ok);
    CHECK_TRUE(receive_within(b, got, kArrival) == CanResult::ok);
    CHECK_TRUE(got.rtr);
    CHECK_EQUAL(0x705u, got.id);

    // Our own frames do not come back to us.
    CHECK_TRUE(receive_within(a, got, 20 * kNsPerMs) == CanResult::timeout);
    allocations = count.count();
  }
  CHECK_EQUAL(0u, allocations);
  CHECK_EQUAL(2u, a.stats().tx_frames);
  CHECK_EQUAL(1u, a.stats().rx_frames);
  CHECK_EQUAL(1u, a.stats().rx_timeouts);
  CHECK_EQUAL(1u, b.stats().tx_frames);
  CHECK_EQUAL(2u, b.stats().rx_frames);
  // Invalid frames are refused, not sent.
  CHECK_TRUE(a.send(frame(0x800, 1), a.now()) == CanResult::error);
  CHECK_TRUE(a.send(frame(0x100, 9), a.now()) == CanResult::error);
  CHECK_EQUAL(2u, a.stats().tx_frames);
}

TEST(SocketCanHil, FiltersPassExactlyTheFramesAskedFor) {
  SocketCanIface a, b;
  open_or_fail(a);
  open_or_fail(b);
  RawSocket raw(vcan_name());
  CHECK_TRUE(raw.ok());
  CanFrame got;

  // Default after open: every base frame, no 29-bit frame.
  CHECK_TRUE(raw.write(CAN_EFF_FLAG | 0x181, 1));
  CHECK_TRUE(raw.write(0x123, 1));
  CHECK_TRUE(receive_within(b, got, kArrival) == CanResult::ok);
  CHECK_EQUAL(0x123u, got.id);

  // TPDO1 of node 1 and every heartbeat (0x700..0x77F).
  const CanFilter filters[] = {{0x181, 0x7FF}, {0x700, 0x780}};
  {
    test::CountAllocations count;
    CHECK_TRUE(b.set_filters(filters, 2));
    CHECK_EQUAL(0u, count.count());
  }
  const std::uint32_t sent[] = {0x181, 0x182, 0x701, 0x000, 0x77F, 0x780, 0x281};
  for (std::uint32_t id : sent) CHECK_TRUE(a.send(frame(id, 2), a.now() + kArrival) == CanResult::ok);
  CHECK_TRUE(raw.write(CAN_EFF_FLAG | 0x181, 1));
  const std::uint32_t expected[] = {0x181, 0x701, 0x77F};
  for (std::uint32_t id : expected) {
    CHECK_TRUE(receive_within(b, got, kArrival) == CanResult::ok);
    CHECK_EQUAL(id, got.id);
  }
  CHECK_TRUE(receive_within(b, got, 20 * kNsPerMs) == CanResult::timeout);

  // Frames queued under the old filters are not returned under the new ones.
  CHECK_TRUE(a.send(frame(0x701, 1), a.now() + kArrival) == CanResult::ok);
  CHECK_TRUE(a.send(frame(0x181, 1), a.now() + kArrival) == CanResult::ok);
  const CanFilter only_tpdo[] = {{0x181, 0x7FF}};
  usleep(20000);  // both are queued at b by now
  CHECK_TRUE(b.set_filters(only_tpdo, 1));
  CHECK_TRUE(receive_within(b, got, kArrival) == CanResult::ok);
  CHECK_EQUAL(0x181u, got.id);

  // An empty set receives nothing; more than kMaxFilters is refused.
  CHECK_TRUE(b.set_filters(nullptr, 0));
  CHECK_TRUE(a.send(frame(0x181, 1), a.now() + kArrival) == CanResult::ok);
  CHECK_TRUE(receive_within(b, got, 20 * kNsPerMs) == CanResult::timeout);
  CanFilter many[hal::CanIface::kMaxFilters + 1] = {};
  CHECK_FALSE(b.set_filters(many, hal::CanIface::kMaxFilters + 1));
  CHECK_TRUE(b.set_filters(many, hal::CanIface::kMaxFilters));
  CHECK_EQUAL(0u, b.stats().rx_dropped);  // 29-bit frames never reach the driver
  CHECK_EQUAL(0u, b.stats().syscall_errors);
}

TEST(SocketCanHil, ReceiveTimesOutAtItsDeadline) {
  SocketCanIface can;
  open_or_fail(can);
  CHECK_TRUE(can.set_filters(nullptr, 0));  // nothing from other tests' traffic
  CanFrame got;
  constexpr int kRuns = 20;
  TimeNs late[kRuns];
  for (int i = 0; i < kRuns; ++i) {
    const TimeNs deadline = can.now() + 10 * kNsPerMs;
    CHECK_TRUE(can.receive(got, deadline) == CanResult::timeout);
    late[i] = can.now() - deadline;
    CHECK_TRUE(late[i] >= 0);  // never before the deadline
  }
  // A deadline already passed: one look at the queue, no wait.
  const TimeNs t0 = can.now();
  CHECK_TRUE(can.receive(got, t0 - kNsPerMs) == CanResult::timeout);
  const TimeNs immediate = can.now() - t0;
  std::sort(late, late + kRuns);
  const TimeNs median = late[kRuns / 2];
  const int stalled = static_cast<int>(std::count_if(late, late + kRuns, [](TimeNs t) { return t >= 20 * kNsPerMs; }));
  std::printf("\nsocketcan_check: receive timeout lateness over %d x 10 ms: median %lld us, max %lld us, "
              "%d at 20 ms or more; deadline in the past returns after %lld us\n",
              kRuns, static_cast<long long>(median / kNsPerUs), static_cast<long long>(late[kRuns - 1] / kNsPerUs),
              stalled, static_cast<long long>(immediate / kNsPerUs));
  // Generous for the TCG guest on a shared host (measured there: mean 0.5-0.8
  // ms, max up to 4.6 ms; a native host shows tens of microseconds). The
  // median, not the mean: one stall of the whole guest by a loaded host (188
  // ms once, in a clean-clone run beside two builds) is the host's, not the
  // driver's; a driver that waits past its deadline does so every time.
  CHECK_TRUE(median < 5 * kNsPerMs);
  CHECK_TRUE(stalled <= 2);
  CHECK_EQUAL(static_cast<std::uint64_t>(kRuns + 1), can.stats().rx_timeouts);
}

TEST(SocketCanHil, StampsAreMonotonicAndCloseToNow) {
  SocketCanIface a, b;
  open_or_fail(a);
  open_or_fail(b);
  const CanFilter mine[] = {{0x3A0, 0x7F0}};
  CHECK_TRUE(b.set_filters(mine, 1));
  constexpr int kFrames = 100;
  const TimeNs start = b.now();
  TimeNs previous = 0, worst_age = 0;
  CanFrame got;
  for (int i = 0; i < kFrames; ++i) {
    const TimeNs before_send = b.now();
    CHECK_TRUE(a.send(frame(0x3A0 + (i & 0xF), 1), a.now() + kArrival) == CanResult::ok);
    CHECK_TRUE(receive_within(b, got, kArrival) == CanResult::ok);
    const TimeNs after = b.now();
    CHECK_TRUE(got.stamp != 0);
    CHECK_TRUE(got.stamp >= previous);
    // Stamped between the send and the return of receive(), within a small
    // error of the realtime-to-monotonic offset.
    CHECK_TRUE(got.stamp >= before_send - kNsPerMs);
    CHECK_TRUE(got.stamp <= after + kNsPerMs);
    const TimeNs age = after - got.stamp;
    worst_age = age > worst_age ? age : worst_age;
    previous = got.stamp;
  }
  std::printf("\nsocketcan_check: %d stamps monotonic, worst age at return of receive() %lld us (%lld ms run)\n",
              kFrames, static_cast<long long>(worst_age / kNsPerUs),
              static_cast<long long>((b.now() - start) / kNsPerMs));
}

TEST(SocketCanHil, ErrorFramesSetTheBusStateAndAreNotData) {
  SocketCanIface can;
  open_or_fail(can);
  CHECK_TRUE(can.set_filters(nullptr, 0));  // error frames are not subject to data filters
  RawSocket raw(vcan_name());
  CHECK_TRUE(raw.ok());
  CanFrame got;

  // vcan passes error frames a socket writes (the kernel's can_send does not
  // refuse CAN_ERR_FLAG); a driver would send them for a real controller.
  std::uint8_t passive[8] = {};
  passive[1] = CAN_ERR_CRTL_TX_PASSIVE;
  CHECK_TRUE(raw.write(CAN_ERR_FLAG | CAN_ERR_CRTL, CAN_ERR_DLC, passive));
  CHECK_TRUE(receive_within(can, got, 50 * kNsPerMs) == CanResult::timeout);
  if (can.stats().error_frames == 0) FAIL("vcan did not pass an error frame written by a raw socket");
  CHECK_TRUE(can.state() == CanBusState::error_passive);

  CHECK_TRUE(raw.write(CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC));
  CHECK_TRUE(receive_within(can, got, kArrival) == CanResult::bus_off);
  CHECK_TRUE(can.state() == CanBusState::bus_off);
  CHECK_EQUAL(1u, can.stats().bus_off);
  // Bus-off: nothing is sent, and a receive that finds nothing says bus_off.
  CHECK_TRUE(can.send(frame(0x181, 1), can.now() + kArrival) == CanResult::bus_off);
  CHECK_TRUE(receive_within(can, got, 10 * kNsPerMs) == CanResult::bus_off);

  // The kernel's restart (restart-ms) reports CAN_ERR_RESTARTED.
  CHECK_TRUE(raw.write(CAN_ERR_FLAG | CAN_ERR_RESTARTED, CAN_ERR_DLC));
  CHECK_TRUE(receive_within(can, got, 50 * kNsPerMs) == CanResult::timeout);
  CHECK_TRUE(can.state() == CanBusState::error_active);
  CHECK_EQUAL(1u, can.stats().restarts);
  CHECK_TRUE(can.send(frame(0x181, 1), can.now() + kArrival) == CanResult::ok);

  // No ACK, a protocol violation: counted, no state change.
  CHECK_TRUE(raw.write(CAN_ERR_FLAG | CAN_ERR_ACK | CAN_ERR_BUSERROR, CAN_ERR_DLC));
  std::uint8_t stuff[8] = {};
  stuff[2] = CAN_ERR_PROT_STUFF;
  CHECK_TRUE(raw.write(CAN_ERR_FLAG | CAN_ERR_PROT | CAN_ERR_BUSERROR, CAN_ERR_DLC, stuff));
  // Not subscribed: lost arbitration never reaches the driver.
  CHECK_TRUE(raw.write(CAN_ERR_FLAG | CAN_ERR_LOSTARB, CAN_ERR_DLC));
  CHECK_TRUE(receive_within(can, got, 50 * kNsPerMs) == CanResult::timeout);
  CHECK_EQUAL(1u, can.stats().no_ack);
  CHECK_EQUAL(1u, can.stats().protocol_violations);
  CHECK_EQUAL(5u, can.stats().error_frames);
  CHECK_EQUAL(0u, can.stats().rx_frames);  // none came back as data
  std::printf("\nsocketcan_check: error frames from a raw socket on %s: passed by vcan, %llu decoded\n", vcan_name(),
              static_cast<unsigned long long>(can.stats().error_frames));
}

namespace {
// `n` 8-byte frames on ids base + (i & 0xFF), each send with `wait` [ns] to its deadline; counted by result.
struct Burst {
  int ok = 0, overflow = 0, other = 0;
  TimeNs time = 0;
};
Burst send_burst(SocketCanIface& can, std::uint32_t base, int n, TimeNs wait) {
  Burst b;
  const TimeNs t0 = can.now();
  for (int i = 0; i < n; ++i) {
    const CanResult r = can.send(frame(base + static_cast<std::uint32_t>(i & 0xFF), 8, static_cast<std::uint8_t>(i)),
                                 can.now() + wait);
    (r == CanResult::ok ? b.ok : r == CanResult::tx_overflow ? b.overflow : b.other) += 1;
  }
  b.time = can.now() - t0;
  return b;
}
}  // namespace

TEST(SocketCanHil, BurstWithoutReaderIsCountedNotFatal) {
  SocketCanIface a, b;
  open_or_fail(a);
  open_or_fail(b);
  const CanFilter burst_ids[] = {{0x500, 0x700}};
  CHECK_TRUE(b.set_filters(burst_ids, 1));
  constexpr int kBurst = 1000;
  const Burst burst = send_burst(a, 0x500, kBurst, 10 * kNsPerMs);
  const int ok = burst.ok, overflow = burst.overflow, other = burst.other;
  const TimeNs send_time = burst.time;
  CHECK_EQUAL(0, other);
  CHECK_EQUAL(static_cast<std::uint64_t>(ok), a.stats().tx_frames);
  CHECK_EQUAL(static_cast<std::uint64_t>(overflow), a.stats().tx_dropped);

  // Now b reads what its receive queue kept; the kernel reports the frames it
  // dropped with the next frame queued after the drops.
  int received = 0;
  CanFrame got;
  while (receive_within(b, got, 50 * kNsPerMs) == CanResult::ok) ++received;
  const std::uint64_t dropped_before_marker = b.stats().rx_dropped;
  CHECK_TRUE(a.send(frame(0x5FF, 1), a.now() + kArrival) == CanResult::ok);
  CHECK_TRUE(receive_within(b, got, kArrival) == CanResult::ok);
  CHECK_EQUAL(0x5FFu, got.id);
  const std::uint64_t dropped = b.stats().rx_dropped;
  std::printf("\nsocketcan_check: burst of %d frames in %lld ms without a reader: sent %d, tx_overflow %d "
              "(tx_overflows %llu); the reader then got %d, rx_dropped %llu (%llu before the next frame)\n",
              kBurst, static_cast<long long>(send_time / kNsPerMs), ok, overflow,
              static_cast<unsigned long long>(a.stats().tx_overflows), received,
              static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(dropped_before_marker));
  CHECK_EQUAL(static_cast<std::uint64_t>(ok), static_cast<std::uint64_t>(received) + dropped);
  CHECK_EQUAL(0u, b.stats().syscall_errors);
}

// Run on an interface throttled by a token-bucket qdisc (throttled.sh: vcan has
// no queue of its own, so nothing else makes its device queue overflow): the
// kernel refuses frames with ENOBUFS, which send() retries until its deadline.
TEST_GROUP(SocketCanTxOverflow) {
  void setup() override {
    if (vcan_name()[0] == '\0') FAIL("OSFTDE_VCAN is not set: run this through tests/hil/throttled.sh in a hil session");
  }
};

namespace {
// One-try sends until one finds the queue full.
void fill_queue(SocketCanIface& can) {
  for (int i = 0; i < 100 && can.send(frame(0x2F0, 1), can.now()) == CanResult::ok; ++i) {
  }
}
}  // namespace

TEST(SocketCanTxOverflow, FullQueueIsRetriedUntilTheDeadlineThenDropped) {
  SocketCanIface a, b;
  open_or_fail(a);
  open_or_fail(b);
  const CanFilter burst_ids[] = {{0x200, 0x700}};
  CHECK_TRUE(b.set_filters(burst_ids, 1));

  // Deadline now: one try each, no waiting.
  constexpr int kBurst = 200;
  const Burst burst = send_burst(a, 0x200, kBurst, 0);
  const int ok = burst.ok, overflow = burst.overflow, other = burst.other;
  const TimeNs burst_time = burst.time;
  CHECK_EQUAL(0, other);
  if (overflow == 0) FAIL("no send overflowed: is the qdisc of throttled.sh on this interface?");
  CHECK_EQUAL(static_cast<std::uint64_t>(overflow), a.stats().tx_dropped);
  CHECK_EQUAL(static_cast<std::uint64_t>(overflow), a.stats().tx_overflows);
  CHECK_EQUAL(static_cast<std::uint64_t>(ok), a.stats().tx_frames);

  // On a full queue a send with a short deadline gives up at it, not much
  // later (unless the qdisc happens to send one meanwhile).
  fill_queue(a);
  const TimeNs deadline = a.now() + 5 * kNsPerMs;
  const CanResult short_wait = a.send(frame(0x2FE, 1), deadline);
  const TimeNs late = a.now() - deadline;
  std::printf("\nsocketcan_check: a 5 ms send on the full queue: %s, %lld us after its deadline\n",
              hal::to_string(short_wait), static_cast<long long>(late / kNsPerUs));
  CHECK_TRUE(short_wait == CanResult::tx_overflow || short_wait == CanResult::ok);
  // The last retry pause ends at the deadline; what comes on top is the
  // wake-up latency (milliseconds in the TCG guest, see ReceiveTimesOutAtItsDeadline).
  if (short_wait == CanResult::tx_overflow) CHECK_TRUE(late >= 0 && late < 20 * kNsPerMs);

  // A send with time to wait is retried until the qdisc has room.
  std::uint64_t retries = 0;
  CanResult long_wait = CanResult::error;
  for (int attempt = 0; attempt < 5 && retries == 0; ++attempt) {
    fill_queue(a);
    const std::uint64_t before = a.stats().tx_overflows;
    long_wait = a.send(frame(0x2FF, 1), a.now() + 5000 * kNsPerMs);
    retries = a.stats().tx_overflows - before;
    CHECK_TRUE(long_wait == CanResult::ok);
  }
  CHECK_TRUE(retries > 0);

  // Every frame handed over arrives (or b's own queue overflowed, counted).
  int received = 0;
  CanFrame got;
  while (receive_within(b, got, 2000 * kNsPerMs) == CanResult::ok) ++received;
  std::printf("\nsocketcan_check: throttled burst of %d one-try sends in %lld ms: ok %d, tx_overflow %d; "
              "a 5 s send: %s after %llu retries; "
              "received %d, rx_dropped %llu; totals tx_frames %llu tx_overflows %llu tx_dropped %llu\n",
              kBurst, static_cast<long long>(burst_time / kNsPerMs), ok, overflow, hal::to_string(long_wait),
              static_cast<unsigned long long>(retries), received,
              static_cast<unsigned long long>(b.stats().rx_dropped),
              static_cast<unsigned long long>(a.stats().tx_frames),
              static_cast<unsigned long long>(a.stats().tx_overflows),
              static_cast<unsigned long long>(a.stats().tx_dropped));
  CHECK_EQUAL(a.stats().tx_frames, static_cast<std::uint64_t>(received) + b.stats().rx_dropped);
  CHECK_EQUAL(0u, a.stats().syscall_errors);
}
