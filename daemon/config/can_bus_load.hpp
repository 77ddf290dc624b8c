#pragma once
// The bus load a CAN configuration implies: the frames of one control cycle (SYNC, the drive's
// RPDO1, TPDO1 and TPDO2, the inclinometer's TPDO1, the I/O module's TPDO1 when the buttons come
// over CAN) plus the heartbeats (the master's and each node's, at their own periods), in bits on
// the wire at the configured bit rate, counting the worst case of bit stuffing.
//
// A classical CAN base frame (11-bit identifier) with n data bytes has
//   SOF 1 + identifier 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 + data 8n + CRC 15  = 34 + 8n bits
//   that are subject to bit stuffing, then CRC delimiter 1 + ACK slot and delimiter 2 + EOF 7
//   + interframe space (intermission) 3 = 13 bits that are not:
//   47 + 8n bits in all, the 3 bits of interframe space included.
// Stuffing inserts a bit after 5 equal bits; the stuffed bits themselves count towards the next
// run, so the worst case is one stuff bit per 4 bits after the first 5: floor((34 + 8n - 1) / 4)
// (Davis, Burns, Bril, Lukkien, "Controller Area Network (CAN) schedulability analysis: refuted,
// revisited and revised", Real-Time Systems 35, 2007, eq. 1-2). Worst case per frame:
//   bits(n) = 47 + 8n + floor((33 + 8n) / 4);  bits(8) = 135, bits(0) = 55.
// Check by hand: five 8-byte frames per 1 ms at 1 Mbit/s = 5 * 135 / 1000 = 67.5 %,
// "roughly two thirds". (Without stuffing the same frames take 5 * 111 bits = 55.5 %.)
//
// EMCY and SDO traffic are events, not part of the cycle, and are not counted.

#include <cstdint>
#include <string>
#include <vector>

#include "daemon/config/can_config.hpp"

namespace antisway::config {

// Worst-case bits on the wire of one classical CAN base frame with `data_bytes` (0..8) bytes,
// the 3-bit interframe space included.
constexpr unsigned can_frame_bits_worst_case(unsigned data_bytes) {
  return 47 + 8 * data_bytes + (34 + 8 * data_bytes - 1) / 4;
}

struct BusLoadFrame {
  std::string name;  // e.g. "drive RPDO1"
  std::uint32_t cob_id = 0;
  unsigned data_bytes = 0;
  double frames_per_s = 0.0;
  unsigned bits = 0;  // worst case per frame
};

struct BusLoadEstimate {
  std::vector<BusLoadFrame> frames;
  double bits_per_s = 0.0;
  double bitrate_bps = 0.0;
  double load = 0.0;  // bits_per_s / bitrate_bps, 1.0 = the bus is full
};

// The load with the cyclic frames sent every `cycle_s` (normally can.sync_period_s).
// Throws std::invalid_argument for a cycle or bit rate that is not finite and > 0.
BusLoadEstimate estimate_bus_load(const CanConfig& config, double cycle_s);
double bus_load(const CanConfig& config, double cycle_s);

}  // namespace antisway::config
