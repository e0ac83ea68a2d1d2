// Reset and exception vectors of the Cortex-M7 image: the vector table at 0x0,
// Reset_Handler (copy .data from its load address in flash, zero .bss, paint
// the stack for its high-water mark, FPU on, static constructors, main, exit
// through semihosting), the SysTick interrupt and fault handlers that report
// through semihosting and exit with status 3 instead of hanging.
#include <cstdint>
#include <cstring>

#include "semihosting.hpp"
#include "startup.hpp"
#include "systick_clock.hpp"

extern "C" {
extern std::uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end, __stack_bottom, __stack_top;
using InitFn = void (*)();
extern InitFn __init_array_start[], __init_array_end[];
int image_main();  // main.cpp (ISO C++ does not let a program call main)
void Reset_Handler();
void SysTick_Handler();
void Default_Handler();
void HardFault_Handler();
}

namespace osftde::m7 {
volatile std::uint32_t g_systick_ms = 0;

std::size_t stack_high_water_bytes() {
  const auto* p = reinterpret_cast<const std::uint32_t*>(&__stack_bottom);
  const auto* top = reinterpret_cast<const std::uint32_t*>(&__stack_top);
  while (p < top && *p == kStackPaint) ++p;
  return static_cast<std::size_t>(reinterpret_cast<const char*>(top) - reinterpret_cast<const char*>(p));
}
std::size_t stack_reserved_bytes() {
  return static_cast<std::size_t>(reinterpret_cast<const char*>(&__stack_top) -
                                  reinterpret_cast<const char*>(&__stack_bottom));
}
}  // namespace osftde::m7

namespace {

[[noreturn]] void fault(const char* what) {
  std::uint32_t cfsr = *reinterpret_cast<volatile std::uint32_t*>(0xE000ED28u);
  std::uint32_t hfsr = *reinterpret_cast<volatile std::uint32_t*>(0xE000ED2Cu);
  osftde::m7::print("FAULT: %s (CFSR 0x%08lx HFSR 0x%08lx)\n", what, static_cast<unsigned long>(cfsr),
                    static_cast<unsigned long>(hfsr));
  osftde::m7::semihost_exit(3);
}
}  // namespace

extern "C" {

// Runs on the initial stack before .data/.bss exist: touches neither.
__attribute__((noreturn, used)) void Reset_Handler() {
  // FPU on (CP10, CP11 full access) before any floating-point instruction.
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u) |= 0xFu << 20;
  __asm__ volatile("dsb\n isb" ::: "memory");
  std::uint32_t* src = &__data_load;
  for (std::uint32_t* dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0;
  // Paint the stack below the current frame (the handler's own few words stay).
  std::uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &__stack_bottom; p < sp - 16;) *p++ = osftde::m7::kStackPaint;
  for (InitFn* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  osftde::m7::semihost_exit(image_main());
}

void SysTick_Handler() { osftde::m7::g_systick_ms = osftde::m7::g_systick_ms + 1; }
void HardFault_Handler() { fault("hard fault"); }
void MemManage_Handler() { fault("memory management fault"); }
void BusFault_Handler() { fault("bus fault"); }
void UsageFault_Handler() { fault("usage fault"); }
void Default_Handler() { fault("unexpected exception or interrupt"); }

// The image is C++ without exceptions or RTTI and without libsupc++; these
// are what the compiler's code still refers to. A pure virtual call is
// reported as a fault. Static destructors never run (image_main's return goes
// straight to the semihosting exit), so their registrations are dropped.
void __cxa_pure_virtual() { fault("pure virtual call"); }
int __cxa_atexit(void (*)(void*), void*, void*) { return 0; }
void* __dso_handle = nullptr;

// The 16 system vectors. The image enables no external interrupt (the board's
// UARTs, timers, ...), so the table ends there.
__attribute__((section(".isr_vector"), used)) const void* const g_vector_table[16] = {
    &__stack_top,
    reinterpret_cast<const void*>(&Reset_Handler),
    reinterpret_cast<const void*>(&Default_Handler),     // NMI
    reinterpret_cast<const void*>(&HardFault_Handler),
    reinterpret_cast<const void*>(&MemManage_Handler),
    reinterpret_cast<const void*>(&BusFault_Handler),
    reinterpret_cast<const void*>(&UsageFault_Handler),
    nullptr, nullptr, nullptr, nullptr,                    // reserved
    reinterpret_cast<const void*>(&Default_Handler),     // SVCall
    reinterpret_cast<const void*>(&Default_Handler),     // DebugMonitor
    nullptr,                                             // reserved
    reinterpret_cast<const void*>(&Default_Handler),     // PendSV
    reinterpret_cast<const void*>(&SysTick_Handler),
};
}
