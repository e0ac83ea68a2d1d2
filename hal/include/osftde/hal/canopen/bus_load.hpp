// Bus load of the cyclic exchange: worst-case bits on the wire per control
// period for the configured nodes and PDOs, and the highest control rate a
// bus allows. A CAN 2.0A data frame with n data bytes has 47 + 8n bits and at
// most floor((34 + 8n - 1) / 4) stuff bits (the 34 + 8n bits from SOF to the
// CRC are stuffed; worst case one stuff bit per 4 after the first: Davis et
// al., "Controller Area Network (CAN) schedulability analysis", 2007, eq. 1).
#pragma once

#include <cstdint>

namespace osftde::hal::canopen {

constexpr int worst_case_frame_bits(int data_bytes) {
  return 47 + 8 * data_bytes + (34 + 8 * data_bytes - 1) / 4;
}

struct BusLoadInput {
  int nodes = 0;              // drives on this bus
  int rpdo_bytes[2] = {4, 0}; // per node per cycle; 0 = PDO not used
  int tpdo_bytes[2] = {8, 4};
  bool sync = true;           // this bus carries a SYNC each cycle
  double bitrate = 1e6;       // [bit/s]
  double period = 1e-3;       // control period [s]
  double heartbeat_period = 0.1;  // producer time of every node and of the firmware [s]; 0 = none
};

struct BusLoad {
  int bits_per_cycle = 0;      // worst case, cyclic frames only
  double heartbeat_bits_per_cycle = 0.0;  // heartbeats averaged over a cycle
  double utilisation = 0.0;    // (cyclic + heartbeat) / bits available in one period
  double max_rate_hz = 0.0;    // highest control rate at which the cyclic frames fit
  bool fits() const { return utilisation <= 1.0; }
};

BusLoad bus_load(const BusLoadInput& in);

}  // namespace osftde::hal::canopen
