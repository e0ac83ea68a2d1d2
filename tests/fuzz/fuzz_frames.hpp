// What every CAN fuzz target reads: a sequence of 11-byte records, each one
// classic CAN frame as a receive would hand it over, plus a few control bits:
//
//   bytes 0-1  identifier word, little endian:
//                bits 0..10   the COB-ID (frame.id)
//                bit  11      RTR (frame.rtr)
//                bits 12..15  `ctl`, 0..15: what the target makes of it (time
//                             advance, the receive's result, a mapping record;
//                             each target's header says)
//   byte  2    dlc, the whole byte (0..255): decoders must refuse dlc > 8 and
//              never read past the data
//   bytes 3-10 data[0..7] (all 8 are stored; bytes past dlc must not matter)
//
// A trailing partial record is ignored. tests/fuzz/make_seeds.py writes seeds
// in this layout.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "osftde/hal/can/can_iface.hpp"

namespace osftde::fuzz {

constexpr std::size_t kRecordSize = 11;

struct Record {
  hal::CanFrame frame;
  std::uint8_t ctl = 0;  // bits 12..15 of the identifier word
};

inline std::size_t record_count(std::size_t size) { return size / kRecordSize; }

inline Record record_at(const std::uint8_t* data, std::size_t i) {
  const std::uint8_t* p = data + i * kRecordSize;
  const unsigned word = static_cast<unsigned>(p[0]) | static_cast<unsigned>(p[1]) << 8;
  Record r;
  r.frame.id = word & 0x7FFu;
  r.frame.rtr = (word & 0x800u) != 0;
  r.ctl = static_cast<std::uint8_t>(word >> 12);
  r.frame.dlc = p[2];
  for (std::size_t k = 0; k < 8; ++k) r.frame.data[k] = p[3 + k];
  return r;
}

// The bytes a decoder may read: data[0 .. min(dlc, 8)).
inline std::size_t payload_bytes(const hal::CanFrame& f) { return f.dlc < 8 ? f.dlc : 8; }

// The same frame with every byte past the payload changed: a decoder that
// honours dlc returns exactly what it returned for `f`.
inline hal::CanFrame with_garbage_past_dlc(const hal::CanFrame& f) {
  hal::CanFrame g = f;
  for (std::size_t k = payload_bytes(f); k < 8; ++k) g.data[k] = static_cast<std::uint8_t>(~f.data[k] ^ 0x5A);
  return g;
}

inline bool same_frame(const hal::CanFrame& a, const hal::CanFrame& b) {
  if (a.id != b.id || a.dlc != b.dlc || a.rtr != b.rtr) return false;
  for (std::size_t k = 0; k < payload_bytes(a); ++k)
    if (a.data[k] != b.data[k]) return false;
  return true;
}

[[noreturn]] inline void check_failed(const char* what, const char* file, int line) {
  std::fprintf(stderr, "fuzz invariant violated: %s (%s:%d)\n", what, file, line);
  std::abort();  // libFuzzer reports a deadly signal and writes the input as crash-*
}

}  // namespace osftde::fuzz

// An invariant of the code under test: abort (a libFuzzer crash) when false.
#define FUZZ_CHECK(cond) \
  ((cond) ? static_cast<void>(0) : ::osftde::fuzz::check_failed(#cond, __FILE__, __LINE__))
