#include "daemon/app/event_log.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <string>

#include "control/qp_solver.hpp"
#include "daemon/core/supervisor.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/canopen/nmt.hpp"

namespace antisway::app {

EventLine describe_event(const core::CoreEvent& e, std::int64_t t0_ns) {
  using core::EventKind;
  const double t = static_cast<double>(e.time_ns - t0_ns) * 1e-9;
  const char* reason = e.reason ? e.reason : "";
  switch (e.kind) {
    case EventKind::kStateChange: {
      const auto from = static_cast<core::SupervisorState>(e.from);
      const auto to = static_cast<core::SupervisorState>(e.to);
      const EventSeverity s =
          to == core::SupervisorState::kFault ? EventSeverity::kError : EventSeverity::kInfo;
      if (from == to) {  // a new phase of the stop (Supervisor::enter_stop_phase)
        return {s, fmt::format("t={:.3f} s supervisor: {}, {}: {}", t, core::to_string(to),
                               core::to_string(static_cast<core::StopPhase>(e.code)), reason)};
      }
      return {s, fmt::format("t={:.3f} s supervisor: {} -> {}: {}", t, core::to_string(from),
                             core::to_string(to), reason)};
    }
    case EventKind::kFault:
      return {EventSeverity::kError, fmt::format("t={:.3f} s fault: {}", t, reason)};
    case EventKind::kStopRequest:
      return {EventSeverity::kInfo, fmt::format("t={:.3f} s stop requested: {}", t, reason)};
    case EventKind::kOverrun:
      return {EventSeverity::kWarning,
              fmt::format("t={:.3f} s overrun: tick {:.0f} period(s) late ({:.3f} ms)", t,
                          e.value_a, e.value_b * 1e-6)};
    case EventKind::kHeartbeat: {
      namespace co = drivers::canopen;
      // value_a: the reported NMT state, -1 without one. A node reaching operational (after the
      // NMT start of commissioning) is the normal course, not a warning.
      const bool has_state = e.value_a >= 0.0;
      const auto state = static_cast<co::NmtState>(static_cast<int>(e.value_a));
      const bool to_operational =
          static_cast<co::HeartbeatEventKind>(e.code) == co::HeartbeatEventKind::kStateChanged &&
          has_state && state == co::NmtState::kOperational;
      const std::string state_text =
          has_state ? fmt::format(" ({})", co::to_string(state)) : std::string();
      return {to_operational ? EventSeverity::kInfo : EventSeverity::kWarning,
              fmt::format("t={:.3f} s heartbeat of node {}: {}{}", t, e.node, reason, state_text)};
    }
    case EventKind::kEmcy:
      return {
          EventSeverity::kWarning,
          fmt::format("t={:.3f} s EMCY from node {}: code 0x{:04X} ({}), error register 0x{:02X}",
                      t, e.node, e.code, reason, static_cast<unsigned>(e.value_a))};
    case EventKind::kPlanRejected:
      return {EventSeverity::kWarning,
              fmt::format("t={:.3f} s MPC plan rejected ({}): {}", t,
                          control::to_string(static_cast<control::SolveStatus>(e.code)), reason)};
    case EventKind::kPlanShifted:
      // A plan one period late is the previous plan's own continuation (u_bar_2), and happens
      // now and then on a loaded machine; longer is worth a warning.
      return {e.value_a <= 1.0 ? EventSeverity::kDebug : EventSeverity::kWarning,
              fmt::format("t={:.3f} s running on the shifted plan ({:.0f} period(s)): {}", t,
                          e.value_a, reason)};
    case EventKind::kPlanExpired:
      return {
          EventSeverity::kWarning,
          fmt::format("t={:.3f} s MPC plan expired ({:.0f} ticks old): {}", t, e.value_a, reason)};
    case EventKind::kMalformedFrame:
      return {EventSeverity::kWarning,
              fmt::format("t={:.3f} s malformed frame on 0x{:03X}: {}", t, e.code, reason)};
    case EventKind::kSendFailed:
      return {EventSeverity::kWarning,
              fmt::format("t={:.3f} s send failed on 0x{:03X} (result {:.0f}): {}", t, e.code,
                          e.value_a, reason)};
    case EventKind::kDegraded:
      return {EventSeverity::kError,
              fmt::format("t={:.3f} s DEGRADED: {}: open-loop ZV-shaped reference, no sway "
                          "feedback",
                          t, reason)};
    case EventKind::kBusState:
      return {e.code == 0 ? EventSeverity::kInfo : EventSeverity::kError,
              fmt::format("t={:.3f} s CAN bus: {}", t, reason)};
    case EventKind::kBusRecovery:
      return {EventSeverity::kWarning,
              fmt::format("t={:.3f} s CAN bus recovery attempt {:.0f}: {}", t, e.value_a, reason)};
    case EventKind::kFaultReset:
      return {EventSeverity::kWarning, fmt::format("t={:.3f} s fault reset: {}", t, reason)};
    case EventKind::kButtonsLost:
      return {EventSeverity::kError,
              fmt::format("t={:.3f} s buttons read as released: {}", t, reason)};
    case EventKind::kJog:
      return {EventSeverity::kInfo, fmt::format("t={:.3f} s jog {} ({:+.3f} m/s, {:.3f} m): {}", t,
                                                e.code, e.value_a, e.value_b, reason)};
    case EventKind::kHoist: {
      // A hoist fault is an error; reaching or leaving a soft limit and enabling are the normal
      // course.
      const EventSeverity s = e.code == 0 ? EventSeverity::kError : EventSeverity::kInfo;
      return {s, fmt::format("t={:.3f} s hoist: {} (rope {:.3f} m, {:+.3f} m/s)", t, reason,
                             e.value_a, e.value_b)};
    }
    case EventKind::kSendRetried:
      return {EventSeverity::kWarning,
              fmt::format("t={:.3f} s {:.0f} frame(s) kept after a full transmit queue sent a "
                          "tick late: {}",
                          t, e.value_a, reason)};
    case EventKind::kNonFiniteForce:
    case EventKind::kEstimatorReset:
    case EventKind::kSetpointSaturated:
      break;
  }
  return {EventSeverity::kWarning,
          fmt::format("t={:.3f} s {}: {}", t, core::to_string(e.kind), reason)};
}

void log_event_line(const EventLine& line) {
  switch (line.severity) {
    case EventSeverity::kDebug:
      spdlog::debug("{}", line.text);
      return;
    case EventSeverity::kInfo:
      spdlog::info("{}", line.text);
      return;
    case EventSeverity::kWarning:
      spdlog::warn("{}", line.text);
      return;
    case EventSeverity::kError:
      spdlog::error("{}", line.text);
      return;
  }
}

}  // namespace antisway::app
