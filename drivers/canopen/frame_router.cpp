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

}  // namespace antisway::drivers::canopen
