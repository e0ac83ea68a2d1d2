// libFuzzer target: PDO unpacking (hal/canopen/pdo.hpp) by the firmware's
// mappings (kRpdo1, kTpdo1Full, kTpdo1Lean, kTpdo2) and by arbitrary ones,
// and the CiA 402 words the firmware reads out of them.
//
// Records (fuzz_frames.hpp): a record with ctl == 15 is a mapping record and
// replaces the arbitrary mapping: count = its dlc byte (0..255: beyond 8 must
// be refused), entry i = map_entry(id, i + 1, data[i]) (the bit length is
// any byte: only 8, 16, 32 are valid). Every other record is a PDO frame,
// unpacked by the four named mappings and the current arbitrary one. Checked:
//  - unpack_pdo() accepts exactly when the mapping is valid(), the frame is
//    not RTR and its dlc is the mapping's length (so never dlc > 8);
//  - valid() implies count <= 8, 8/16/32-bit entries and at most 64 bits;
//  - an unpacked value fits its entry's bits, and pack_pdo() of the values
//    gives back the frame (id, dlc, every data byte);
//  - the result does not depend on the bytes past dlc;
//  - TPDO1's statusword decodes to a valid CiA 402 state, RPDO1's
//    controlword to a valid command in every state; as_signed() of a value
//    is its two's-complement reading.
#include <cstddef>
#include <cstdint>

#include "fuzz_frames.hpp"
#include "osftde/hal/canopen/cia402.hpp"
#include "osftde/hal/canopen/pdo.hpp"

namespace {

using namespace osftde;
using namespace osftde::hal::canopen;
namespace cia = osftde::hal::cia402;
using osftde::hal::CanFrame;

bool valid_state(cia::State s) { return static_cast<unsigned>(s) <= static_cast<unsigned>(cia::State::unknown); }
bool valid_command(cia::Command c) { return static_cast<unsigned>(c) <= static_cast<unsigned>(cia::Command::none); }

std::int64_t reference_signed(std::uint32_t v, int bits) {
  const std::int64_t x = v;
  return bits >= 32 ? static_cast<std::int32_t>(v) : (x >= (std::int64_t{1} << (bits - 1)) ? x - (std::int64_t{1} << bits) : x);
}

// Unpacks `f` by `m` and checks the result; true if unpacked.
bool unpack_checked(const PdoMapping& m, const CanFrame& f, std::uint32_t* values) {
  const bool valid = m.valid();
  if (valid) {
    FUZZ_CHECK(m.count <= 8);
    int bits = 0;
    for (int i = 0; i < m.count; ++i) {
      const int b = entry_bits(m.entries[static_cast<std::size_t>(i)]);
      FUZZ_CHECK(b == 8 || b == 16 || b == 32);
      bits += b;
    }
    FUZZ_CHECK(bits <= 64 && bits == m.bits() && m.bytes() * 8 == bits);
  }
  for (int i = 0; i < 8; ++i) values[i] = 0xDEADBEEF;
  const bool ok = unpack_pdo(m, f, values);
  FUZZ_CHECK(ok == (valid && !f.rtr && f.dlc == m.bytes()));
  std::uint32_t again[8] = {};
  FUZZ_CHECK(unpack_pdo(m, fuzz::with_garbage_past_dlc(f), again) == ok);
  if (!ok) return false;
  FUZZ_CHECK(f.dlc <= 8);
  for (int i = 0; i < m.count; ++i) {
    const int b = entry_bits(m.entries[static_cast<std::size_t>(i)]);
    FUZZ_CHECK(b >= 32 || values[i] < (1u << b));
    FUZZ_CHECK(again[i] == values[i]);
    FUZZ_CHECK(as_signed(values[i], b) == reference_signed(values[i], b));
  }
  const CanFrame packed = pack_pdo(m, f.id, values);
  FUZZ_CHECK(fuzz::same_frame(packed, f));
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  PdoMapping arbitrary = kTpdo1Full;
  const std::size_t n = fuzz::record_count(size);
  for (std::size_t r = 0; r < n; ++r) {
    const fuzz::Record rec = fuzz::record_at(data, r);
    const CanFrame& f = rec.frame;
    if (rec.ctl == 15) {
      arbitrary = PdoMapping{};
      arbitrary.count = f.dlc;
      for (std::size_t i = 0; i < 8; ++i)
        arbitrary.entries[i] = map_entry(static_cast<std::uint16_t>(0x6000 | f.id), static_cast<std::uint8_t>(i + 1), f.data[i]);
      continue;
    }
    std::uint32_t v[8];
    if (unpack_checked(kRpdo1, f, v)) {
      const auto controlword = static_cast<std::uint16_t>(v[0]);
      for (int s = 0; s <= static_cast<int>(cia::State::unknown); ++s)
        FUZZ_CHECK(valid_command(cia::decode_controlword(controlword, static_cast<cia::State>(s))));
      FUZZ_CHECK(as_signed(v[1], 16) >= -32768 && as_signed(v[1], 16) <= 32767);
    }
    for (const PdoMapping* m : {&kTpdo1Full, &kTpdo1Lean}) {
      if (unpack_checked(*m, f, v)) {
        const cia::State s = cia::decode_statusword(static_cast<std::uint16_t>(v[0]));
        FUZZ_CHECK(valid_state(s));
        FUZZ_CHECK(cia::to_string(s)[0] != '?');
      }
    }
    unpack_checked(kTpdo2, f, v);
    unpack_checked(arbitrary, f, v);
  }
  return 0;
}
