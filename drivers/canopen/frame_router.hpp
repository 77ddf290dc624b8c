#pragma once
// Which CANopen service a received frame belongs to, from its COB-ID by the CiA 301 predefined
// connection set (decode_cob_id): NMT, SYNC, TIME, EMCY, TPDO/RPDO n, SDO response/request,
// NMT error control (heartbeat, boot-up, node guarding). One classification for the daemon's
// loop and the test master, so neither keeps its own ID ranges. It only names the service; the
// device drivers still check length and RTR, and a PDO COB-ID configured outside the predefined
// set is theirs to claim (kOther frames go to them as well). Pure, no allocation.

#include <cstdint>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"

namespace antisway::drivers::canopen {

enum class FrameService : std::uint8_t {
  kNmt,           // 0x000: NMT module control
  kSync,          // 0x080
  kTime,          // 0x100
  kEmcy,          // 0x080 + node
  kTpdo,          // 0x180/0x280/0x380/0x480 + node
  kRpdo,          // 0x200/0x300/0x400/0x500 + node
  kSdoResponse,   // 0x580 + node (server -> client)
  kSdoRequest,    // 0x600 + node (client -> server)
  kErrorControl,  // 0x700 + node: heartbeat, boot-up, node guarding
  kExtended,      // 29-bit identifier: outside the predefined connection set
  kOther,         // 11-bit identifier the predefined connection set does not define
};
const char* to_string(FrameService service);

struct RoutedFrame {
  FrameService service = FrameService::kOther;
  NodeId node = 0;          // the node the COB-ID names; 0 for NMT, SYNC, TIME, other
  unsigned pdo_number = 0;  // 1..4 for kTpdo / kRpdo, else 0
  bool remote = false;      // RTR frame (for error control: a node guarding request)
};

RoutedFrame route_frame(const CanFrame& frame);

}  // namespace antisway::drivers::canopen
