#include "osftde/hal/canopen/pdo.hpp"

#include "osftde/hal/canopen/protocol.hpp"

namespace osftde::hal::canopen {

CanFrame pack_pdo(const PdoMapping& m, std::uint32_t cob_id, const std::uint32_t* values) {
  CanFrame f;
  f.id = cob_id;
  if (!m.valid()) return f;  // an invalid mapping packs nothing (DLC 0)
  f.dlc = static_cast<std::uint8_t>(m.bytes());
  int offset = 0;
  for (int i = 0; i < m.count; ++i) {
    const int bytes = entry_bits(m.entries[static_cast<std::size_t>(i)]) / 8;
    put_le(f, offset, bytes, values[i]);
    offset += bytes;
  }
  return f;
}

bool unpack_pdo(const PdoMapping& m, const CanFrame& f, std::uint32_t* values) {
  if (!m.valid() || f.rtr || f.dlc != m.bytes()) return false;
  int offset = 0;
  for (int i = 0; i < m.count; ++i) {
    const int bytes = entry_bits(m.entries[static_cast<std::size_t>(i)]) / 8;
    values[i] = get_le(f, offset, bytes);
    offset += bytes;
  }
  return true;
}

}  // namespace osftde::hal::canopen
