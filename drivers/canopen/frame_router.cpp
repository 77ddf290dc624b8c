#include "drivers/canopen/frame_router.hpp"

namespace antisway::drivers::canopen {

const char* to_string(FrameService service) {
  switch (service) {
    case FrameService::kNmt:
      return "NMT";
    case FrameService::kSync:
      return "SYNC";
    case FrameService::kTime:
      return "TIME";
    case FrameService::kEmcy:
      return "EMCY";
    case FrameService::kTpdo:
      return "TPDO";
    case FrameService::kRpdo:
      return "RPDO";
    case FrameService::kSdoResponse:
      return "SDO response";
    case FrameService::kSdoRequest:
      return "SDO request";
    case FrameService::kErrorControl:
      return "NMT error control";
    case FrameService::kExtended:
      return "extended";
    case FrameService::kOther:
      return "other";
  }
  return "unknown";
}

RoutedFrame route_frame(const CanFrame& frame) {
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
