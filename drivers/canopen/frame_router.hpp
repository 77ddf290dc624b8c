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

// Inline: the loop calls it for every received frame.
constexpr RoutedFrame route_frame(const CanFrame& frame) {
  RoutedFrame r;
  r.remote = frame.rtr;
  if (frame.extended) {
    r.service = FrameService::kExtended;
    return r;
  }
  const auto parts = decode_cob_id(frame.id);
  if (!parts) return r;
  r.node = parts->node;
  // The PDO function codes step by 0x100 from TPDO1 (0x180) and RPDO1 (0x200).
  const auto pdo_number = [&](FunctionCode first) {
    return 1u + (static_cast<unsigned>(parts->function) - static_cast<unsigned>(first)) / 0x100u;
  };
  switch (parts->function) {
    case FunctionCode::kNmt:
      r.service = FrameService::kNmt;
      break;
    case FunctionCode::kSyncOrEmcy:
      r.service = parts->node == 0 ? FrameService::kSync : FrameService::kEmcy;
      break;
    case FunctionCode::kTime:
      r.service = FrameService::kTime;
      break;
    case FunctionCode::kTpdo1:
    case FunctionCode::kTpdo2:
    case FunctionCode::kTpdo3:
    case FunctionCode::kTpdo4:
      r.service = FrameService::kTpdo;
      r.pdo_number = pdo_number(FunctionCode::kTpdo1);
      break;
    case FunctionCode::kRpdo1:
    case FunctionCode::kRpdo2:
    case FunctionCode::kRpdo3:
    case FunctionCode::kRpdo4:
      r.service = FrameService::kRpdo;
      r.pdo_number = pdo_number(FunctionCode::kRpdo1);
      break;
    case FunctionCode::kSdoTx:
      r.service = FrameService::kSdoResponse;
      break;
    case FunctionCode::kSdoRx:
      r.service = FrameService::kSdoRequest;
      break;
    case FunctionCode::kHeartbeat:
      r.service = FrameService::kErrorControl;
      break;
  }
  return r;
}

}  // namespace antisway::drivers::canopen
