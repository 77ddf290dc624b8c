#include "daemon/core/core_events.hpp"

namespace antisway::core {

const char* to_string(EventKind kind) {
  switch (kind) {
    case EventKind::kStateChange:
      return "state change";
    case EventKind::kFault:
      return "fault";
    case EventKind::kStopRequest:
      return "stop request";
    case EventKind::kOverrun:
      return "overrun";
    case EventKind::kHeartbeat:
      return "heartbeat";
    case EventKind::kEmcy:
      return "EMCY";
    case EventKind::kNonFiniteForce:
      return "non-finite force";
    case EventKind::kPlanRejected:
      return "plan rejected";
    case EventKind::kPlanShifted:
      return "shifted plan";
    case EventKind::kPlanExpired:
      return "plan expired";
    case EventKind::kEstimatorReset:
      return "estimator reset";
    case EventKind::kMalformedFrame:
      return "malformed frame";
    case EventKind::kSendFailed:
      return "send failed";
    case EventKind::kSetpointSaturated:
      return "set-point saturated";
  }
  return "unknown event";
}

}  // namespace antisway::core
