// Process data objects: a mapping (CiA 301 7.4.8: entries index << 16 |
// subindex << 8 | bit length) and the pack/unpack of a PDO frame by it. The
// mappings the firmware configures at bring-up are named here.
#pragma once

#include <array>
#include <cstdint>

#include "osftde/hal/can/can_iface.hpp"

namespace osftde::hal::canopen {

constexpr std::uint32_t map_entry(std::uint16_t index, std::uint8_t sub, std::uint8_t bits) {
  return static_cast<std::uint32_t>(index) << 16 | static_cast<std::uint32_t>(sub) << 8 | bits;
}
constexpr std::uint16_t entry_index(std::uint32_t e) { return static_cast<std::uint16_t>(e >> 16); }
constexpr std::uint8_t entry_subindex(std::uint32_t e) { return static_cast<std::uint8_t>(e >> 8); }
constexpr std::uint8_t entry_bits(std::uint32_t e) { return static_cast<std::uint8_t>(e); }

struct PdoMapping {
  std::uint8_t count = 0;
  std::array<std::uint32_t, 8> entries{};
  // Whole bytes only: every object mapped here is 8, 16 or 32 bits.
  constexpr int bits() const {
    int b = 0;
    for (int i = 0; i < count && i < 8; ++i) b += entry_bits(entries[static_cast<std::size_t>(i)]);
    return b;
  }
  constexpr int bytes() const { return (bits() + 7) / 8; }
  constexpr bool valid() const {
    if (count > 8 || bits() > 64) return false;
    for (int i = 0; i < count; ++i) {
      const int b = entry_bits(entries[static_cast<std::size_t>(i)]);
      if (b != 8 && b != 16 && b != 32) return false;
    }
    return true;
  }
};

// The default process data, one SYNC period each (see README "CAN"):
//  RPDO1 controlword + target torque (4 bytes);
//  TPDO1 statusword + position actual + torque actual (8 bytes) - `full`,
//        or statusword + position actual (6 bytes) - `lean`, when the bus
//        load needs the 20 bits per node per cycle;
//  TPDO2 velocity actual (4 bytes).
constexpr PdoMapping kRpdo1{2, {map_entry(0x6040, 0, 16), map_entry(0x6071, 0, 16)}};
constexpr PdoMapping kTpdo1Full{3, {map_entry(0x6041, 0, 16), map_entry(0x6064, 0, 32), map_entry(0x6077, 0, 16)}};
constexpr PdoMapping kTpdo1Lean{2, {map_entry(0x6041, 0, 16), map_entry(0x6064, 0, 32)}};
constexpr PdoMapping kTpdo2{1, {map_entry(0x606C, 0, 32)}};

// Writes values[i] (its low entry_bits bits) in mapping order, little endian.
CanFrame pack_pdo(const PdoMapping& m, std::uint32_t cob_id, const std::uint32_t* values);
// Reads values[i] (zero-extended) in mapping order; false when the frame's
// DLC is not the mapping's length (CiA 301: a too-short PDO is not processed,
// EMCY 0x8210).
bool unpack_pdo(const PdoMapping& m, const CanFrame& f, std::uint32_t* values);

// Sign extension of a mapped value of `bits` bits.
constexpr std::int32_t as_signed(std::uint32_t v, int bits) {
  if (bits >= 32) return static_cast<std::int32_t>(v);
  const std::uint32_t sign = 1u << (bits - 1);
  return static_cast<std::int32_t>((v ^ sign) - sign);
}

}  // namespace osftde::hal::canopen
