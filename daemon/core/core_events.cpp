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
    case EventKind::kDegraded:
      return "degraded";
    case EventKind::kBusState:
      return "bus state";
    case EventKind::kBusRecovery:
      return "bus recovery";
    case EventKind::kFaultReset:
      return "fault reset";
    case EventKind::kButtonsLost:
      return "buttons lost";
    case EventKind::kSendRetried:
      return "send retried";
    case EventKind::kJog:
      return "jog";
    case EventKind::kHoist:
      return "hoist";
  }
  return "unknown event";
}

}  // namespace antisway::core
