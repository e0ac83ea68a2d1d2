// libFuzzer target: the CiA 402 words (hal/canopen/cia402.hpp):
// decode_statusword, decode_controlword, the device's transitions and the
// master's next_controlword, against a reference written here from the
// tables of CiA 402-2 (statusword table 30, controlword table 7, the
// transitions of the state machine, fig. 8).
//
// The domain is small, so LLVMFuzzerInitialize checks all of it once
// (65536 statuswords; 65536 controlwords in each of the 9 states; every
// operating state x wanted state for next_controlword). The fuzzed part then
// walks the state machine with the words of the records (fuzz_frames.hpp:
// data[0..7] as four little-endian words, alternately a statusword read and a
// controlword applied; ctl & 3 picks the master's wanted state, whose
// controlword is applied after each record), checking at each step:
//  - a decoded state / command is a valid enum and equals the reference;
//  - the device's transition equals the reference; from an operating state
//    it never leads to not ready / fault / unknown (those are the device's own);
//  - the statusword of a state decodes to it, whatever the bits outside the
//    state masks (warning, remote, internal limit, ... as the emulator sets them).
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "fuzz_frames.hpp"
#include "osftde/hal/canopen/cia402.hpp"

namespace {

using namespace osftde::hal::cia402;

constexpr int kStates = static_cast<int>(State::unknown) + 1;

// Table 30. Returns unknown when no pattern matches; aborts if two match
// (the patterns are disjoint).
State reference_state(std::uint16_t w) {
  struct Pattern { std::uint16_t mask, value; State state; };
  static constexpr Pattern kTable[] = {
      {0x4F, 0x00, State::not_ready_to_switch_on},  // x0xx 0000
      {0x4F, 0x40, State::switch_on_disabled},      // x1xx 0000
      {0x6F, 0x21, State::ready_to_switch_on},      // x01x 0001
      {0x6F, 0x23, State::switched_on},             // x01x 0011
      {0x6F, 0x27, State::operation_enabled},       // x01x 0111
      {0x6F, 0x07, State::quick_stop_active},       // x00x 0111
      {0x4F, 0x0F, State::fault_reaction_active},   // x0xx 1111
      {0x4F, 0x08, State::fault},                   // x0xx 1000
  };
  State found = State::unknown;
  int matches = 0;
  for (const Pattern& p : kTable)
    if ((w & p.mask) == p.value) {
      found = p.state;
      ++matches;
    }
  FUZZ_CHECK(matches <= 1);
  return found;
}

bool operating(State s) {
  return s == State::switch_on_disabled || s == State::ready_to_switch_on || s == State::switched_on ||
         s == State::operation_enabled || s == State::quick_stop_active;
}

// Table 7 and the transitions of fig. 8 (fault reset, bit 7, is an edge the
// caller detects; the automatic transitions 0, 1, 12-14 are the device's).
State reference_next(State s, std::uint16_t c) {
  const bool enable_voltage = (c & 0x2) != 0, no_quick_stop = (c & 0x4) != 0;
  if (!enable_voltage) {  // disable voltage, 0xxx xx0x: 7, 9, 10, 12
    return s == State::ready_to_switch_on || s == State::switched_on || s == State::operation_enabled ||
                   s == State::quick_stop_active
               ? State::switch_on_disabled
               : s;
  }
  if (!no_quick_stop) {  // quick stop, 0xxx x01x: 7, 10, 11
    if (s == State::ready_to_switch_on || s == State::switched_on) return State::switch_on_disabled;
    if (s == State::operation_enabled) return State::quick_stop_active;
    return s;
  }
  if ((c & 0x7) == 0x6) {  // shutdown, 0xxx x110: 2, 6, 8
    return s == State::switch_on_disabled || s == State::switched_on || s == State::operation_enabled
               ? State::ready_to_switch_on
               : s;
  }
  if ((c & 0xF) == 0x7) {  // switch on (3) / disable operation (5), 0xxx 0111
    if (s == State::ready_to_switch_on || s == State::operation_enabled) return State::switched_on;
    return s;
  }
  // 0xxx 1111: enable operation (4, 16), from ready to switch on: switch on + enable (3 + 4)
  if (s == State::ready_to_switch_on || s == State::switched_on || s == State::quick_stop_active)
    return State::operation_enabled;
  return s;
}

State step(State s, std::uint16_t controlword) {
  const Command c = decode_controlword(controlword, s);
  FUZZ_CHECK(static_cast<int>(c) <= static_cast<int>(Command::none));
  const State next = device_transition(s, c);
  FUZZ_CHECK(static_cast<int>(next) < kStates);
  FUZZ_CHECK(next == reference_next(s, controlword));
  if (operating(s)) FUZZ_CHECK(operating(next));
  return next;
}

void check_statusword(std::uint16_t w) {
  const State s = decode_statusword(w);
  FUZZ_CHECK(static_cast<int>(s) < kStates);
  FUZZ_CHECK(s == reference_state(w));
}

void check_state_roundtrip(State s, std::uint16_t other_bits) {
  if (s == State::unknown) return;
  const std::uint16_t w = encode_statusword(s);
  FUZZ_CHECK(decode_statusword(w) == s);
  // Bits outside both masks (0x4F | 0x6F = 0x6F): voltage enabled, warning, remote, ...
  FUZZ_CHECK(decode_statusword(static_cast<std::uint16_t>((w & 0x6F) | (other_bits & ~0x6F))) == s);
}

constexpr State kWanted[4] = {State::operation_enabled, State::switched_on, State::switch_on_disabled,
                              State::quick_stop_active};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  for (std::uint32_t w = 0; w <= 0xFFFF; ++w) {
    const auto word = static_cast<std::uint16_t>(w);
    check_statusword(word);
    for (int s = 0; s < kStates; ++s) {
      step(static_cast<State>(s), word);
      check_state_roundtrip(static_cast<State>(s), word);
    }
  }
  // The master's controlword sequence toward each wanted state, from every
  // operating state: never out of the operating states, and it arrives
  // within 4 SYNCs where the device can get there on commands alone (quick
  // stop active only from operation enabled; out of quick stop active toward
  // switched on the device's own transition 12 is what ends it).
  for (const State wanted : kWanted) {
    for (int s0 = 0; s0 < kStates; ++s0) {
      State s = static_cast<State>(s0);
      if (!operating(s)) continue;
      const bool reachable = wanted == State::quick_stop_active
                                 ? s == State::operation_enabled || s == State::quick_stop_active
                                 : !(wanted == State::switched_on && s == State::quick_stop_active);
      int steps = 0;
      while (s != wanted && steps < 8) {
        s = step(s, next_controlword(s, wanted, false));
        ++steps;
      }
      if (reachable && (s != wanted || steps > 4)) {
        std::fprintf(stderr, "next_controlword: %s -> %s not reached in 4 steps (at %s)\n", to_string(static_cast<State>(s0)),
                     to_string(wanted), to_string(s));
        FUZZ_CHECK(!"next_controlword does not reach the wanted state");
      }
    }
  }
  // Fault: the master alternates the fault reset edge; the words are 0 and 0x80.
  FUZZ_CHECK(next_controlword(State::fault, State::operation_enabled, true) == cw::cmd_fault_reset);
  FUZZ_CHECK(next_controlword(State::fault, State::operation_enabled, false) == 0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  State s = State::switch_on_disabled;
  const std::size_t n = osftde::fuzz::record_count(size);
  for (std::size_t r = 0; r < n; ++r) {
    const osftde::fuzz::Record rec = osftde::fuzz::record_at(data, r);
    for (std::size_t k = 0; k < 8; k += 2) {
      const auto w = static_cast<std::uint16_t>(rec.frame.data[k] | rec.frame.data[k + 1] << 8);
      if ((k & 2) == 0) {
        check_statusword(w);
        check_state_roundtrip(s, w);
      } else {
        s = step(s, w);
      }
    }
    s = step(s, next_controlword(s, kWanted[rec.ctl & 3], (rec.ctl & 4) != 0));
    if (!operating(s)) s = State::switch_on_disabled;  // fault reset done by the caller (transition 15)
  }
  return 0;
}
