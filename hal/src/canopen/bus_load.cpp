#include "osftde/hal/canopen/bus_load.hpp"

namespace osftde::hal::canopen {

BusLoad bus_load(const BusLoadInput& in) {
  BusLoad r;
  int per_node = 0;
  for (int b : in.rpdo_bytes) per_node += b > 0 ? worst_case_frame_bits(b) : 0;
  for (int b : in.tpdo_bytes) per_node += b > 0 ? worst_case_frame_bits(b) : 0;
  r.bits_per_cycle = (in.sync ? worst_case_frame_bits(0) : 0) + in.nodes * per_node;
  if (in.heartbeat_period > 0.0)
    r.heartbeat_bits_per_cycle = (in.nodes + 1) * worst_case_frame_bits(1) * in.period / in.heartbeat_period;
  const double available = in.bitrate * in.period;
  r.utilisation = available > 0.0 ? (r.bits_per_cycle + r.heartbeat_bits_per_cycle) / available : 1e9;
  const double heartbeat_rate = in.heartbeat_period > 0.0 ? (in.nodes + 1) * worst_case_frame_bits(1) / in.heartbeat_period : 0.0;
  r.max_rate_hz = r.bits_per_cycle > 0 ? (in.bitrate - heartbeat_rate) / r.bits_per_cycle : 0.0;
  return r;
}

}  // namespace osftde::hal::canopen
