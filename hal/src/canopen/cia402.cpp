#include "osftde/hal/canopen/cia402.hpp"

namespace osftde::hal::cia402 {

const char* to_string(State s) {
  switch (s) {
    case State::not_ready_to_switch_on: return "not_ready_to_switch_on";
    case State::switch_on_disabled: return "switch_on_disabled";
    case State::ready_to_switch_on: return "ready_to_switch_on";
    case State::switched_on: return "switched_on";
    case State::operation_enabled: return "operation_enabled";
    case State::quick_stop_active: return "quick_stop_active";
    case State::fault_reaction_active: return "fault_reaction_active";
    case State::fault: return "fault";
    case State::unknown: return "unknown";
  }
  return "?";
}

State decode_statusword(std::uint16_t s) {
  // Table 30: xxxx xxxx x0xx 0000 not ready; x1xx 0000 switch on disabled;
  // x01x 0001 ready; x01x 0011 switched on; x01x 0111 enabled; x00x 0111 quick
  // stop active; x0xx 1111 fault reaction active; x0xx 1000 fault.
  switch (s & 0x4F) {
    case 0x00: return State::not_ready_to_switch_on;
    case 0x40: return State::switch_on_disabled;
    case 0x0F: return State::fault_reaction_active;
    case 0x08: return State::fault;
    default: break;
  }
  switch (s & 0x6F) {
    case 0x21: return State::ready_to_switch_on;
    case 0x23: return State::switched_on;
    case 0x27: return State::operation_enabled;
    case 0x07: return State::quick_stop_active;
    default: break;
  }
  return State::unknown;
}

std::uint16_t encode_statusword(State s) {
  const std::uint16_t base = sw::voltage_enabled | sw::remote;
  switch (s) {
    case State::not_ready_to_switch_on: return sw::remote;
    case State::switch_on_disabled: return sw::switch_on_disabled | sw::remote;
    case State::ready_to_switch_on: return base | sw::quick_stop | 0x01;
    case State::switched_on: return base | sw::quick_stop | 0x03;
    case State::operation_enabled: return base | sw::quick_stop | 0x07 | sw::follows_command;
    case State::quick_stop_active: return base | 0x07;
    case State::fault_reaction_active: return base | 0x0F;
    case State::fault: return sw::remote | 0x08;
    case State::unknown: return 0xFFFF;
  }
  return 0xFFFF;
}

Command decode_controlword(std::uint16_t c, State current) {
  // Table 7, in the order that makes the patterns unambiguous: bit 1 = 0 is
  // disable voltage whatever else; then bit 2 = 0 is quick stop.
  if ((c & cw::enable_voltage) == 0) return Command::disable_voltage;
  if ((c & cw::quick_stop) == 0) return Command::quick_stop;
  if ((c & 0x07) == 0x06) return Command::shutdown;  // x110
  if ((c & 0x0F) == 0x07) {
    // 0111: switch on from ready; disable operation from enabled.
    return current == State::operation_enabled ? Command::disable_operation : Command::switch_on;
  }
  if ((c & 0x0F) == 0x0F) {
    return current == State::ready_to_switch_on ? Command::switch_on_enable : Command::enable_operation;
  }
  return Command::none;
}

State device_transition(State s, Command cmd) {
  switch (s) {
    case State::switch_on_disabled:
      return cmd == Command::shutdown ? State::ready_to_switch_on : s;  // 2
    case State::ready_to_switch_on:
      switch (cmd) {
        case Command::switch_on: return State::switched_on;                // 3
        case Command::switch_on_enable: return State::operation_enabled;   // 3 + 4
        case Command::disable_voltage: case Command::quick_stop: return State::switch_on_disabled;  // 7
        default: return s;
      }
    case State::switched_on:
      switch (cmd) {
        case Command::enable_operation: return State::operation_enabled;  // 4
        case Command::shutdown: return State::ready_to_switch_on;         // 6
        case Command::disable_voltage: case Command::quick_stop: return State::switch_on_disabled;  // 10
        default: return s;
      }
    case State::operation_enabled:
      switch (cmd) {
        case Command::disable_operation: return State::switched_on;       // 5
        case Command::shutdown: return State::ready_to_switch_on;         // 8
        case Command::disable_voltage: return State::switch_on_disabled;  // 9
        case Command::quick_stop: return State::quick_stop_active;        // 11
        default: return s;
      }
    case State::quick_stop_active:
      switch (cmd) {
        case Command::disable_voltage: return State::switch_on_disabled;  // 12
        case Command::enable_operation: return State::operation_enabled;  // 16 (option codes 5..8 only: caller checks)
        default: return s;
      }
    default:
      return s;  // not ready, fault reaction, fault: only the device's own transitions and fault reset
  }
}

std::uint16_t next_controlword(State current, State wanted, bool fault_reset_edge) {
  if (current == State::fault) return fault_reset_edge ? cw::cmd_fault_reset : 0;
  if (current == State::fault_reaction_active || current == State::not_ready_to_switch_on ||
      current == State::unknown)
    return cw::cmd_disable_voltage;
  switch (wanted) {
    case State::operation_enabled:
      switch (current) {
        case State::switch_on_disabled: return cw::cmd_shutdown;
        case State::ready_to_switch_on: return cw::cmd_switch_on;
        case State::switched_on: case State::operation_enabled: return cw::cmd_enable_operation;
        case State::quick_stop_active: return cw::cmd_disable_voltage;  // leave quick stop the safe way
        default: return cw::cmd_disable_voltage;
      }
    case State::switched_on:
      switch (current) {
        case State::switch_on_disabled: return cw::cmd_shutdown;
        case State::quick_stop_active: return cw::cmd_quick_stop;
        default: return cw::cmd_switch_on;  // ready -> switched on, enabled -> disable operation
      }
    case State::quick_stop_active:
      return current == State::operation_enabled || current == State::quick_stop_active ? cw::cmd_quick_stop
                                                                                          : cw::cmd_disable_voltage;
    default:
      return cw::cmd_disable_voltage;
  }
}

}  // namespace osftde::hal::cia402
