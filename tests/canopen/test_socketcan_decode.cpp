// The SocketCAN driver's error-frame decoding, a pure function, against error
// frames built by hand as the kernel builds them (linux/can/error.h,
// drivers/net/can/dev/dev.c: can_change_state, can_bus_off, can_restart). No
// socket: these run on a host without CAN.
#include <cstdint>
#include <initializer_list>
#include <utility>

#include "osftde/hal/linux/socketcan.hpp"

#include <linux/can/error.h>

#include <CppUTest/TestHarness.h>

using namespace osftde;
using hal::CanBusState;
using hal::CanErrorEvents;
using hal::CanStateChange;
using hal::CanStats;

namespace {

struct ErrorFrame {
  canid_t id = CAN_ERR_FLAG;
  std::uint8_t data[CAN_ERR_DLC] = {};
  std::uint8_t dlc = CAN_ERR_DLC;
};

ErrorFrame error_frame(canid_t classes, std::initializer_list<std::pair<int, std::uint8_t>> bytes = {}) {
  ErrorFrame f;
  f.id = CAN_ERR_FLAG | classes;
  for (const auto& [i, v] : bytes) f.data[i] = v;
  return f;
}

CanErrorEvents decode(const ErrorFrame& f) { return hal::decode_error_frame(f.id, f.data, f.dlc); }

// The counters that no error frame of a test should have touched.
void check_data_counters_untouched(const CanStats& s) {
  CHECK_EQUAL(0u, s.tx_frames);
  CHECK_EQUAL(0u, s.rx_frames);
  CHECK_EQUAL(0u, s.tx_overflows);
  CHECK_EQUAL(0u, s.tx_dropped);
  CHECK_EQUAL(0u, s.rx_dropped);
  CHECK_EQUAL(0u, s.rx_timeouts);
  CHECK_EQUAL(0u, s.syscall_errors);
}

}  // namespace

TEST_GROUP(SocketCanDecode) {
  CanBusState state = CanBusState::error_active;
  CanStats stats;
  CanStateChange apply(const ErrorFrame& f) { return hal::account_error_frame(decode(f), state, stats); }
};

TEST(SocketCanDecode, BusOffEntersBusOffOnce) {
  const ErrorFrame f = error_frame(CAN_ERR_BUSOFF);
  const CanErrorEvents ev = decode(f);
  CHECK_TRUE(ev.is_error_frame);
  CHECK_TRUE(ev.reports_state);
  CHECK_TRUE(ev.state == CanBusState::bus_off);
  CHECK_TRUE(apply(f) == CanStateChange::entered_bus_off);
  CHECK_TRUE(state == CanBusState::bus_off);
  // A second report of the same state is no new entry.
  CHECK_TRUE(apply(f) == CanStateChange::none);
  CHECK_EQUAL(2u, stats.error_frames);
  CHECK_EQUAL(1u, stats.bus_off);
  CHECK_EQUAL(0u, stats.error_passive);
  CHECK_EQUAL(0u, stats.restarts);
  check_data_counters_untouched(stats);
}

TEST(SocketCanDecode, ErrorPassiveOnTransmitWithCounters) {
  const ErrorFrame f = error_frame(CAN_ERR_CRTL | CAN_ERR_CNT, {{1, CAN_ERR_CRTL_TX_PASSIVE}, {6, 128}, {7, 3}});
  const CanErrorEvents ev = decode(f);
  CHECK_TRUE(ev.state == CanBusState::error_passive);
  CHECK_FALSE(ev.controller_problem);
  CHECK_TRUE(ev.has_error_counters);
  CHECK_EQUAL(128, ev.tx_error_counter);
  CHECK_EQUAL(3, ev.rx_error_counter);
  CHECK_TRUE(apply(f) == CanStateChange::other);
  CHECK_TRUE(state == CanBusState::error_passive);
  CHECK_EQUAL(1u, stats.error_passive);
  CHECK_EQUAL(0u, stats.controller_problems);
}

TEST(SocketCanDecode, ErrorPassiveOnReceive) {
  apply(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_RX_PASSIVE}}));
  CHECK_TRUE(state == CanBusState::error_passive);
  CHECK_EQUAL(1u, stats.error_passive);
  CHECK_EQUAL(0u, stats.error_warning);
}

TEST(SocketCanDecode, PassiveWinsOverWarningInOneReport) {
  // tx warning, rx passive: the state is the worse of the two.
  const ErrorFrame f = error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_WARNING | CAN_ERR_CRTL_RX_PASSIVE}});
  CHECK_TRUE(decode(f).state == CanBusState::error_passive);
}

TEST(SocketCanDecode, WarningUpAndDownCountsEachEntry) {
  apply(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_WARNING}}));
  CHECK_TRUE(state == CanBusState::error_warning);
  apply(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_PASSIVE}}));
  // Down from passive to warning is a new entry into warning.
  apply(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_RX_WARNING}}));
  CHECK_TRUE(state == CanBusState::error_warning);
  CHECK_TRUE(apply(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_ACTIVE}})) == CanStateChange::other);
  CHECK_TRUE(state == CanBusState::error_active);
  CHECK_EQUAL(2u, stats.error_warning);
  CHECK_EQUAL(1u, stats.error_passive);
  CHECK_EQUAL(4u, stats.error_frames);
  CHECK_EQUAL(0u, stats.controller_problems);
}

TEST(SocketCanDecode, NoAckIsCountedAsNoAckNotAsProtocolViolation) {
  // As drivers report it: a bus error whose cause is the missing ACK.
  const ErrorFrame f = error_frame(CAN_ERR_ACK | CAN_ERR_BUSERROR);
  const CanErrorEvents ev = decode(f);
  CHECK_TRUE(ev.no_ack);
  CHECK_TRUE(ev.bus_error);
  CHECK_FALSE(ev.protocol_violation);
  CHECK_FALSE(ev.reports_state);
  CHECK_TRUE(apply(f) == CanStateChange::none);
  CHECK_EQUAL(1u, stats.no_ack);
  CHECK_EQUAL(0u, stats.protocol_violations);
  CHECK_TRUE(state == CanBusState::error_active);
}

TEST(SocketCanDecode, ProtocolViolationKeepsTypeAndLocation) {
  const ErrorFrame f = error_frame(CAN_ERR_PROT | CAN_ERR_BUSERROR,
                                   {{2, CAN_ERR_PROT_STUFF | CAN_ERR_PROT_TX}, {3, CAN_ERR_PROT_LOC_DATA}});
  const CanErrorEvents ev = decode(f);
  CHECK_TRUE(ev.protocol_violation);
  CHECK_EQUAL(CAN_ERR_PROT_STUFF | CAN_ERR_PROT_TX, ev.protocol_type);
  CHECK_EQUAL(CAN_ERR_PROT_LOC_DATA, ev.protocol_location);
  apply(f);
  CHECK_EQUAL(1u, stats.protocol_violations);
  CHECK_EQUAL(0u, stats.no_ack);
  // A bus error without details is a protocol violation too (counted once per frame).
  apply(error_frame(CAN_ERR_BUSERROR));
  CHECK_EQUAL(2u, stats.protocol_violations);
}

TEST(SocketCanDecode, RestartedBringsBusOffBackToErrorActive) {
  apply(error_frame(CAN_ERR_BUSOFF));
  const ErrorFrame f = error_frame(CAN_ERR_RESTARTED);
  CHECK_TRUE(decode(f).restarted);
  CHECK_TRUE(apply(f) == CanStateChange::left_bus_off);
  CHECK_TRUE(state == CanBusState::error_active);
  CHECK_EQUAL(1u, stats.bus_off);
  CHECK_EQUAL(1u, stats.restarts);
}

TEST(SocketCanDecode, ControllerRecoveringByItselfCountsARestart) {
  apply(error_frame(CAN_ERR_BUSOFF));
  CHECK_TRUE(apply(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_ACTIVE}})) == CanStateChange::left_bus_off);
  CHECK_TRUE(state == CanBusState::error_active);
  CHECK_EQUAL(1u, stats.restarts);
}

TEST(SocketCanDecode, RestartSeenWithoutTheBusOffIsStillCounted) {
  // The bus-off frame may have been lost (receive queue overflow).
  CHECK_TRUE(apply(error_frame(CAN_ERR_RESTARTED)) == CanStateChange::none);
  CHECK_EQUAL(1u, stats.restarts);
  CHECK_EQUAL(0u, stats.bus_off);
}

TEST(SocketCanDecode, OverflowsAndTransceiverAreControllerProblems) {
  const ErrorFrame overflow = error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_RX_OVERFLOW}});
  CHECK_TRUE(decode(overflow).rx_overflow);
  CHECK_FALSE(decode(overflow).reports_state);
  apply(overflow);
  apply(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_OVERFLOW | CAN_ERR_CRTL_TX_WARNING}}));
  apply(error_frame(CAN_ERR_TRX, {{4, CAN_ERR_TRX_CANH_SHORT_TO_GND}}));
  apply(error_frame(CAN_ERR_TX_TIMEOUT));
  CHECK_EQUAL(4u, stats.controller_problems);
  CHECK_EQUAL(1u, stats.error_warning);
  CHECK_TRUE(state == CanBusState::error_warning);
  CHECK_EQUAL(CAN_ERR_TRX_CANH_SHORT_TO_GND, decode(error_frame(CAN_ERR_TRX, {{4, CAN_ERR_TRX_CANH_SHORT_TO_GND}})).transceiver_status);
}

TEST(SocketCanDecode, ShortFrameReadsMissingBytesAsUnspecified) {
  // dlc 1: data[1] (the controller status) is missing, so is the state.
  ErrorFrame f = error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_PASSIVE}});
  f.dlc = 1;
  CanErrorEvents ev = decode(f);
  CHECK_FALSE(ev.reports_state);
  CHECK_TRUE(ev.controller_problem);  // CAN_ERR_CRTL_UNSPEC
  // dlc 2: it is there.
  f.dlc = 2;
  CHECK_TRUE(decode(f).state == CanBusState::error_passive);
  // dlc 0 with counters flagged: the counters read 0; no bytes are read at all.
  ev = hal::decode_error_frame(CAN_ERR_FLAG | CAN_ERR_CNT | CAN_ERR_BUSOFF, nullptr, 0);
  CHECK_TRUE(ev.has_error_counters);
  CHECK_EQUAL(0, ev.tx_error_counter);
  CHECK_TRUE(ev.state == CanBusState::bus_off);
  // A dlc above 8 reads 8 bytes, no more.
  const std::uint8_t nine[9] = {0, 0, 0, 0, 0, 0, 7, 9, 0xFF};
  ev = hal::decode_error_frame(CAN_ERR_FLAG | CAN_ERR_CNT, nine, 15);
  CHECK_EQUAL(7, ev.tx_error_counter);
  CHECK_EQUAL(9, ev.rx_error_counter);
}

TEST(SocketCanDecode, DataFrameIsNotAnErrorFrame) {
  // The id of a data frame whose bits look like error classes (0x044 = CRTL | BUSOFF).
  const std::uint8_t data[8] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  const CanErrorEvents ev = hal::decode_error_frame(CAN_ERR_CRTL | CAN_ERR_BUSOFF, data, 8);
  CHECK_FALSE(ev.is_error_frame);
  CHECK_FALSE(ev.reports_state);
  CHECK_TRUE(hal::account_error_frame(ev, state, stats) == CanStateChange::none);
  CHECK_EQUAL(0u, stats.error_frames);
  CHECK_TRUE(state == CanBusState::error_active);
}

TEST(SocketCanDecode, GarbageBitsAreIgnored) {
  // Unknown class bits and every data byte set: only the known classes count.
  ErrorFrame f;
  f.id = CAN_ERR_FLAG | 0x1FFFFC00U;
  for (auto& b : f.data) b = 0xFF;
  CanErrorEvents ev = decode(f);
  CHECK_TRUE(ev.is_error_frame);
  CHECK_FALSE(ev.reports_state);
  CHECK_FALSE(ev.no_ack);
  CHECK_FALSE(ev.protocol_violation);
  CHECK_FALSE(ev.controller_problem);
  CHECK_FALSE(ev.has_error_counters);
  CHECK_TRUE(apply(f) == CanStateChange::none);
  CHECK_EQUAL(1u, stats.error_frames);
  CHECK_EQUAL(0u, stats.controller_problems + stats.protocol_violations + stats.no_ack + stats.restarts);
  // Every known class at once with all bits set in the data: bus-off is the
  // state it reports, and each counter moves once.
  f.id = CAN_ERR_FLAG | CAN_ERR_MASK;
  ev = decode(f);
  CHECK_TRUE(ev.state == CanBusState::bus_off);
  CHECK_TRUE(apply(f) == CanStateChange::entered_bus_off);
  CHECK_EQUAL(1u, stats.no_ack);
  CHECK_EQUAL(1u, stats.protocol_violations);
  CHECK_EQUAL(1u, stats.controller_problems);
  CHECK_EQUAL(1u, stats.restarts);
  CHECK_EQUAL(1u, stats.bus_off);
  check_data_counters_untouched(stats);
}

TEST(SocketCanDecode, LostArbitrationIsDecodedButCountsNothing) {
  const ErrorFrame f = error_frame(CAN_ERR_LOSTARB, {{0, 5}});
  CHECK_TRUE(decode(f).lost_arbitration);
  apply(f);
  CHECK_EQUAL(1u, stats.error_frames);
  CHECK_EQUAL(0u, stats.controller_problems + stats.protocol_violations + stats.no_ack);
}
