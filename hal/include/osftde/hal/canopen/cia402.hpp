// CiA 402 (IEC 61800-7-201) drive state machine: the states as the statusword
// 0x6041 reports them, the commands the controlword 0x6040 carries, the
// device's transitions (for the drive emulator) and the master's next command
// toward a wanted state (for the firmware). Pure functions, unit tested
// against the tables of CiA 402-2, 6.2.
#pragma once

#include <cstdint>

namespace osftde::hal::cia402 {

enum class State : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
  unknown,  // a statusword that matches no state (a broken drive or frame)
};
const char* to_string(State s);

// Statusword 0x6041 bits.
namespace sw {
constexpr std::uint16_t ready_to_switch_on = 1u << 0;
constexpr std::uint16_t switched_on = 1u << 1;
constexpr std::uint16_t operation_enabled = 1u << 2;
constexpr std::uint16_t fault = 1u << 3;
constexpr std::uint16_t voltage_enabled = 1u << 4;
constexpr std::uint16_t quick_stop = 1u << 5;  // 0 = quick stop active
constexpr std::uint16_t switch_on_disabled = 1u << 6;
constexpr std::uint16_t warning = 1u << 7;
constexpr std::uint16_t remote = 1u << 9;
constexpr std::uint16_t target_reached = 1u << 10;
constexpr std::uint16_t internal_limit = 1u << 11;
constexpr std::uint16_t follows_command = 1u << 12;  // cyclic synchronous modes: the drive follows the target
}  // namespace sw

// Controlword 0x6040 bits and the device control commands (CiA 402-2, table 7).
namespace cw {
constexpr std::uint16_t switch_on = 1u << 0;
constexpr std::uint16_t enable_voltage = 1u << 1;
constexpr std::uint16_t quick_stop = 1u << 2;  // 0 = quick stop
constexpr std::uint16_t enable_operation = 1u << 3;
constexpr std::uint16_t fault_reset = 1u << 7;
constexpr std::uint16_t halt = 1u << 8;
constexpr std::uint16_t cmd_shutdown = 0x0006;
constexpr std::uint16_t cmd_switch_on = 0x0007;
constexpr std::uint16_t cmd_disable_voltage = 0x0000;
constexpr std::uint16_t cmd_quick_stop = 0x0002;
constexpr std::uint16_t cmd_disable_operation = 0x0007;
constexpr std::uint16_t cmd_enable_operation = 0x000F;
constexpr std::uint16_t cmd_fault_reset = 0x0080;
}  // namespace cw

// The state a statusword reports (CiA 402-2, table 30: masks 0x4F / 0x6F).
State decode_statusword(std::uint16_t statusword);
// The state bits of a statusword for `s` (voltage_enabled and remote set as a
// powered drive under network control reports them; other bits zero).
std::uint16_t encode_statusword(State s);

// What a controlword asks for, as the device reads it (table 7; fault reset is
// the rising edge of bit 7 and is detected by the caller).
enum class Command : std::uint8_t {
  shutdown, switch_on, switch_on_enable, disable_voltage, quick_stop, disable_operation, enable_operation, none,
};
Command decode_controlword(std::uint16_t controlword, State current);

// Quick-stop option code 0x605A (table 39): what the drive does on quick stop.
enum class QuickStopOption : std::int16_t {
  disable_drive = 0,          // coast: torque off at once, then switch on disabled
  slow_down_ramp = 1,         // decelerate, then switch on disabled
  quick_stop_ramp = 2,        // decelerate at the quick-stop deceleration, then switch on disabled
  current_limit = 3,          // decelerate at the current limit, then switch on disabled
  voltage_limit = 4,
  slow_down_ramp_stay = 5,    // 5..8: as 1..4 but stay in quick stop active
  quick_stop_ramp_stay = 6,
  current_limit_stay = 7,
  voltage_limit_stay = 8,
};
constexpr bool stays_in_quick_stop(QuickStopOption o) { return static_cast<int>(o) >= 5; }

// Abort connection option code 0x6007: the drive's reaction to a lost
// connection (heartbeat or RPDO timeout).
enum class AbortConnectionOption : std::int16_t { no_action = 0, fault = 1, disable_voltage = 2, quick_stop = 3 };

// The device side: the state after `cmd` in state `s` (transitions 2-12, 16).
// The automatic ones are the device's own and not here: 0/1 at power-up,
// 13/14 on a fault, 12 at the end of a quick stop when the option code 0x605A
// says so, and 15 (fault reset, a rising edge of bit 7).
State device_transition(State s, Command cmd);

// The master side: the controlword that moves a drive from `current` one step
// toward `wanted` (operation_enabled, switched_on, switch_on_disabled or
// quick_stop_active). Fault needs a fault reset first: the caller alternates
// `fault_reset_edge` to produce the rising edge.
std::uint16_t next_controlword(State current, State wanted, bool fault_reset_edge);

}  // namespace osftde::hal::cia402
