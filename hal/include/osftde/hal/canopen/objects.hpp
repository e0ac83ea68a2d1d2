// The object dictionary entries the firmware and the emulated drive use
// (CiA 301 communication profile, CiA 402 drive profile), with their CANopen
// data types. One list, so the master, the emulator and the EDS test agree.
#pragma once

#include <cstdint>

namespace osftde::hal::canopen {

// CiA 301 data types (table 44), as the EDS names them by number.
enum class DataType : std::uint16_t {
  boolean = 0x0001, integer8 = 0x0002, integer16 = 0x0003, integer32 = 0x0004,
  unsigned8 = 0x0005, unsigned16 = 0x0006, unsigned32 = 0x0007,
  visible_string = 0x0009,  // ISO 646 characters, no terminating NUL; its length is the object's
};
// Bytes of a value of type `t`; 0 for a string (its length varies).
constexpr std::uint8_t size_of(DataType t) {
  switch (t) {
    case DataType::boolean: case DataType::integer8: case DataType::unsigned8: return 1;
    case DataType::integer16: case DataType::unsigned16: return 2;
    case DataType::integer32: case DataType::unsigned32: return 4;
    case DataType::visible_string: return 0;
  }
  return 0;
}

namespace od {
// CiA 301
constexpr std::uint16_t device_type = 0x1000;                // UNSIGNED32 ro
constexpr std::uint16_t error_register = 0x1001;             // UNSIGNED8 ro
constexpr std::uint16_t cycle_period = 0x1006;               // UNSIGNED32 rw, us
constexpr std::uint16_t device_name = 0x1008;                // VISIBLE_STRING const, manufacturer device name
constexpr std::uint16_t hardware_version = 0x1009;           // VISIBLE_STRING const, manufacturer hardware version
constexpr std::uint16_t software_version = 0x100A;           // VISIBLE_STRING const, manufacturer software version
constexpr std::uint16_t consumer_heartbeat_time = 0x1016;    // sub1: UNSIGNED32 rw, node << 16 | ms
constexpr std::uint16_t producer_heartbeat_time = 0x1017;    // UNSIGNED16 rw, ms
constexpr std::uint16_t identity = 0x1018;                   // sub1 vendor id UNSIGNED32 ro
constexpr std::uint16_t rpdo_communication = 0x1400;         // +n: sub1 COB-ID, sub2 type, sub5 event timer
constexpr std::uint16_t rpdo_mapping = 0x1600;               // +n: sub0 count, sub1..8 entries
constexpr std::uint16_t tpdo_communication = 0x1800;         // +n: sub1 COB-ID, sub2 type
constexpr std::uint16_t tpdo_mapping = 0x1A00;
// CiA 402
constexpr std::uint16_t abort_connection_option = 0x6007;    // INTEGER16 rw
constexpr std::uint16_t controlword = 0x6040;                // UNSIGNED16 rw, mappable
constexpr std::uint16_t statusword = 0x6041;                 // UNSIGNED16 ro, mappable
constexpr std::uint16_t quick_stop_option = 0x605A;          // INTEGER16 rw
constexpr std::uint16_t modes_of_operation = 0x6060;         // INTEGER8 rw
constexpr std::uint16_t modes_of_operation_display = 0x6061; // INTEGER8 ro
constexpr std::uint16_t position_actual = 0x6064;            // INTEGER32 ro, mappable, encoder counts
constexpr std::uint16_t velocity_actual = 0x606C;            // INTEGER32 ro, mappable, counts/s
constexpr std::uint16_t target_torque = 0x6071;              // INTEGER16 rw, mappable, per mille of rated torque
constexpr std::uint16_t max_torque = 0x6072;                 // UNSIGNED16 rw, per mille of rated torque
constexpr std::uint16_t rated_torque = 0x6076;               // UNSIGNED32 ro, mN m
constexpr std::uint16_t torque_actual = 0x6077;              // INTEGER16 ro, mappable, per mille
constexpr std::uint16_t interpolation_time_period = 0x60C2;  // sub1 UNSIGNED8 value, sub2 INTEGER8 index (10^index s)
constexpr std::uint16_t encoder_increments = 0x608F;         // sub1 UNSIGNED32 increments, sub2 motor revolutions
constexpr std::uint16_t supported_drive_modes = 0x6502;      // UNSIGNED32 ro
}  // namespace od

constexpr std::uint32_t kDeviceTypeServoDrive = 0x00020192;  // CiA 402 profile, servo drive
constexpr std::int8_t kModeCyclicSynchronousTorque = 10;
constexpr std::uint32_t kSupportsCst = 1u << 9;              // 0x6502 bit 9: cst
constexpr std::uint32_t kPdoCobIdInvalid = 1u << 31;         // 0x14xx/0x18xx sub1 bit 31: PDO does not exist / disabled
constexpr std::uint8_t kPdoSynchronous = 1;                  // transmission type: every SYNC

}  // namespace osftde::hal::canopen
