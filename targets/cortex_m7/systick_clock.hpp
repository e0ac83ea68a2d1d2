// The image's clock: the Cortex-M SysTick timer on the processor clock,
// interrupting once per millisecond; the loop's tick sleeps (WFI) until that
// interrupt. A hal Clock (hal/time.hpp): now() and sleep_until().
//
// now() = whole milliseconds counted by the interrupt + the counter's progress
// within the current one (SYST_CVR counts down from SYST_RVR to 0), so it resolves
// one processor-clock period: 40 ns at mps2-an500's 25 MHz. Under QEMU with
// -icount shift=0 the virtual clock advances 1 ns per guest instruction, so a
// difference of now() is an instruction count, to 40 instructions.
#pragma once

#include <cstdint>

#include "osftde/hal/time.hpp"

namespace osftde::m7 {

struct SysTickRegisters {
  volatile std::uint32_t csr;    // control and status
  volatile std::uint32_t rvr;    // reload value
  volatile std::uint32_t cvr;    // current value
  volatile std::uint32_t calib;  // calibration
};
inline SysTickRegisters& systick() { return *reinterpret_cast<SysTickRegisters*>(0xE000E010u); }

// Incremented by SysTick_Handler (startup.cpp) once per millisecond.
extern volatile std::uint32_t g_systick_ms;

class SysTickClock {
 public:
  static constexpr std::uint32_t kCpuHz = 25'000'000;  // mps2-an500's SYSCLK (QEMU: 25 MHz)
  static constexpr std::uint32_t kCountsPerMs = kCpuHz / 1000;
  static constexpr hal::TimeNs kNsPerCount = hal::kNsPerS / kCpuHz;  // 40 ns

  // Starts the 1 kHz interrupt on the processor clock.
  static void start() {
    auto& st = systick();
    st.csr = 0;
    st.rvr = kCountsPerMs - 1;
    st.cvr = 0;
    st.csr = 0x7;  // CLKSOURCE = processor clock, TICKINT, ENABLE
  }

  hal::TimeNs now() const {
    std::uint32_t ms, cvr;
    do {
      ms = g_systick_ms;
      cvr = systick().cvr;
    } while (ms != g_systick_ms);
    // The interrupt comes as the counter reaches 0 (and it reloads RVR one
    // count later): 0 is the first count of the new millisecond, RVR the second.
    const std::uint32_t elapsed = cvr == 0 ? 0 : kCountsPerMs - cvr;
    return static_cast<hal::TimeNs>(ms) * hal::kNsPerMs + static_cast<hal::TimeNs>(elapsed) * kNsPerCount;
  }

  // Sleeps (WFI) through whole ticks, then waits out the rest of the last
  // millisecond on the counter: the release is the SysTick interrupt when
  // the target lies on a tick, within 40 ns of it otherwise.
  void sleep_until(hal::TimeNs t) const {
    const auto target_ms = static_cast<std::uint32_t>(t / hal::kNsPerMs);
    while (static_cast<std::int32_t>(g_systick_ms - target_ms) < 0) __asm__ volatile("wfi");
    while (now() < t) {
    }
  }
};

}  // namespace osftde::m7
