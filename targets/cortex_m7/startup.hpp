// What startup.cpp tells the image about itself.
#pragma once

#include <cstddef>
#include <cstdint>

namespace osftde::m7 {
inline constexpr std::uint32_t kStackPaint = 0x5AC3A55Cu;
// Bytes of the main stack ever written since reset (painted at reset, scanned from the bottom).
std::size_t stack_high_water_bytes();
std::size_t stack_reserved_bytes();
}  // namespace osftde::m7
