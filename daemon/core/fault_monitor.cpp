#include "daemon/core/fault_monitor.hpp"

namespace antisway::core {

namespace co = drivers::canopen;

namespace {
// A fault reset needs the drive's statusword of the last few cycles (its PDOs flow again).
constexpr std::int64_t kFreshStatusNs = 50'000'000;

// The refusal that also starts the drive (answer_fault_reset compares the pointer).
constexpr const char* kDrivePreOperational =
    "drive pre-operational: NMT start sent; reset again once its PDOs flow";

const char* inclinometer_unhealthy_reason(const FaultResetInputs& in) {
  if (in.inclinometer_heartbeat_missing) return "the inclinometer still fails: heartbeat missing";
  switch (in.inclinometer_status) {
    case drivers::InclinometerStatus::kStale:
      return "the inclinometer still fails: stale (no slope PDO in time)";
    case drivers::InclinometerStatus::kOutOfRange:
      return "the inclinometer still fails: out of range";
    case drivers::InclinometerStatus::kNoData:
      return "the inclinometer still fails: no slope received";
    case drivers::InclinometerStatus::kOk:
      break;
  }
  if (in.inclinometer_frozen) {
    return "the inclinometer still fails: frozen (value unchanged while the cart accelerates)";
  }
  return "the inclinometer still fails";
}

const char* buttons_lost_reason(drivers::InputHealth health) {
  switch (health) {
    case drivers::InputHealth::kStale:
      return "button inputs stale (no PDO or sample in time)";
    case drivers::InputHealth::kReadError:
      return "button inputs read error";
    case drivers::InputHealth::kLinesLost:
      return "button GPIO lines lost (chip gone): released until restart";
    case drivers::InputHealth::kOk:
    case drivers::InputHealth::kNoData:
      break;
  }
  return "button inputs have no data";
}
}  // namespace

const char* to_string(InclinometerFaultReaction reaction) {
  switch (reaction) {
    case InclinometerFaultReaction::kZvOpenLoop:
      return "zv_open_loop";
    case InclinometerFaultReaction::kControlledStop:
      return "controlled_stop";
  }
  return "unknown";
}

FaultDecision FaultMonitor::on_heartbeat(const co::HeartbeatEvent& e, bool commissioned) {
  FaultDecision d;
  if (!commissioned) return d;
  // Leaving operational counts only after the node was seen operational since commissioning
  // (a heartbeat sent before the NMT start still says pre-operational).
  bool& was_operational = operational_seen_[e.node & 0x7F];
  const bool now_operational = e.state && *e.state == co::NmtState::kOperational;
  const bool lost = e.kind == co::HeartbeatEventKind::kTimeout;
  const bool rebooted = e.kind == co::HeartbeatEventKind::kBootUp;
  const bool left_operational = e.kind == co::HeartbeatEventKind::kStateChanged && e.state &&
                                *e.state != co::NmtState::kOperational && was_operational;
  if (rebooted) was_operational = false;
  if (now_operational) was_operational = true;
  const bool is_io = config_.io_node != 0 && e.node == config_.io_node;
  if (is_io && e.kind == co::HeartbeatEventKind::kRecovered) io_lost_ = false;  // then re-arm
  // CiA 301 0x1029: a node drops to pre-operational on a communication error (e.g. the
  // master's heartbeat missing during a bus-off or while its cable was cut). The master starts
  // it again so that its PDOs flow; a fault stays latched until the operator's reset. A node
  // whose heartbeat comes back pre-operational after a loss is started the same way (its loss
  // was the fault; its return is none).
  const bool pre_operational = e.state && *e.state == co::NmtState::kPreOperational;
  if (pre_operational &&
      (left_operational || (e.kind == co::HeartbeatEventKind::kRecovered && was_operational))) {
    d.send_nmt_start = true;
    d.nmt_start_node = e.node;
  }
  if (!lost && !rebooted && !left_operational) return d;
  if (e.node == config_.drive_node) {
    if (rebooted) drive_rebooted_ = true;
    d.fault = lost       ? "drive heartbeat lost"
              : rebooted ? "drive rebooted (boot-up message)"
                         : "drive left NMT operational";
  } else if (e.node == config_.inclinometer_node) {
    const FaultDecision failed =
        fail_inclinometer(lost       ? "inclinometer heartbeat lost"
                          : rebooted ? "inclinometer rebooted (boot-up message)"
                                     : "inclinometer left NMT operational");
    d.inclinometer_failed = failed.inclinometer_failed;
    d.controlled_stop = failed.controlled_stop;
  } else if (config_.hoist_node != 0 && e.node == config_.hoist_node) {
    d.fault_after_stop = lost       ? "hoist drive heartbeat lost"
                         : rebooted ? "hoist drive rebooted (boot-up message)"
                                    : "hoist drive left NMT operational";
  } else if (is_io) {
    io_lost_ = true;
    d.buttons_lost = lose_buttons(lost       ? "I/O module heartbeat lost"
                                  : rebooted ? "I/O module rebooted (boot-up message)"
                                             : "I/O module left NMT operational");
  } else {
    d.controlled_stop = lost       ? "heartbeat of a watched node lost"
                        : rebooted ? "a watched node rebooted"
                                   : "a watched node left NMT operational";
  }
  return d;
}

FaultDecision FaultMonitor::fail_inclinometer(const char* reason) {
  FaultDecision d;
  if (status_.inclinometer_failed) return d;
  status_.inclinometer_failed = true;
  status_.inclinometer_reason = reason;
  d.inclinometer_failed = reason;
  if (!fallback_present_ ||
      config_.on_inclinometer_fault == InclinometerFaultReaction::kControlledStop) {
    d.controlled_stop = reason;
  }
  return d;
}

const char* FaultMonitor::lose_buttons(const char* reason) {
  buttons_armed_ = false;
  if (status_.buttons_lost) return nullptr;
  status_.buttons_lost = true;
  status_.buttons_reason = reason;
  return reason;
}

FaultDecision FaultMonitor::on_emcy(const co::Emcy& emcy, bool commissioned) {
  FaultDecision d;
  if (emcy.is_error_reset()) return d;
  status_.last_emcy_code = emcy.error_code;
  status_.last_emcy_node = emcy.node;
  status_.last_emcy_text = co::emcy_error_code_text(emcy.error_code);
  if (!commissioned) return d;
  if (emcy.node == config_.drive_node) {
    d.fault = "EMCY from the drive";
  } else if (config_.hoist_node != 0 && emcy.node == config_.hoist_node) {
    // The hoist drive's own fault reaction and brake hold the load; the travel stops sway-free.
    d.fault_after_stop = "EMCY from the hoist drive";
  } else {
    d.controlled_stop = "EMCY from a sensor node";
  }
  return d;
}

FaultDecision FaultMonitor::check_inclinometer(drivers::InclinometerStatus status, bool frozen,
                                               bool estimate_started, bool commissioned) {
  if (!estimate_started || !commissioned || status_.inclinometer_failed) return {};
  if (status != drivers::InclinometerStatus::kOk) {
    return fail_inclinometer(status == drivers::InclinometerStatus::kStale
                                 ? "inclinometer stale (no slope PDO in time)"
                                 : "inclinometer out of range");
  }
  if (frozen) {
    return fail_inclinometer("inclinometer frozen (value unchanged while the cart accelerates)");
  }
  return {};
}

FaultDecision FaultMonitor::on_bus(BusAction action, drivers::BusState state, const char* reason) {
  status_.bus_state = state;
  FaultDecision d;
  switch (action) {
    case BusAction::kNone:
    case BusAction::kAttemptRecovery:  // the caller asks the bus; nothing to decide
      return d;
    case BusAction::kControlledStop:
      d.controlled_stop = reason;
      break;
    case BusAction::kFault:
      d.fault = reason;
      break;
    case BusAction::kRecovered:
      // Nodes that dropped to pre-operational while the bus was off (their master heartbeat
      // consumer timed out) process PDOs again; the fault stays latched for the operator.
      d.send_nmt_start = true;
      d.nmt_start_node = 0;
      break;
  }
  status_.bus_reason = reason;
  d.bus_event = true;
  return d;
}

ButtonsDecision FaultMonitor::on_buttons(const ButtonInputs& in) {
  ButtonsDecision d;
  if (io_lost_) return d;  // lose_buttons() ran when the module's heartbeat said so
  if (in.health != drivers::InputHealth::kOk) {
    // No data yet at start-up is not a loss; anything after the buttons were armed is.
    if (buttons_armed_) {
      d.lost = lose_buttons(buttons_lost_reason(in.health));
    }
    return d;
  }
  if (in.both_pressed) {
    d.both_pressed = true;
    d.both_pressed_began = !both_pressed_;
    both_pressed_ = true;
    buttons_armed_ = false;  // both released first, then a single button counts again
    return d;
  }
  both_pressed_ = false;
  if (!buttons_armed_) {
    // Presses count again only after every button was seen released (a travel or hoist button
    // held while the inputs were away, or at start-up, starts neither the cart nor the hook).
    if (in.sample.forward || in.sample.backward || in.sample.hoist_up || in.sample.hoist_down) {
      return d;
    }
    buttons_armed_ = true;
    status_.buttons_lost = false;
    status_.buttons_reason = "";
  }
  d.buttons = in.sample;
  return d;
}

const char* FaultMonitor::fault_reset_refusal(const FaultResetInputs& in) const {
  if (in.drive_heartbeat_missing) return "the drive's heartbeat is still missing";
  if (!in.drive_have_status || in.drive_status_age_ns >= kFreshStatusNs) {
    // A drive that came back pre-operational sends no PDOs until it is started.
    return in.drive_pre_operational ? kDrivePreOperational
                                    : "no fresh statusword from the drive (its PDOs are missing)";
  }
  if (in.cart_beyond_speed_limit) {
    return "the cart runs faster than the speed limit (pushed or coasting): reset once it has "
           "slowed (the drive needs safety.overspeed_margin_mps to take it over)";
  }
  if (drive_rebooted_) {
    return "the drive rebooted since commissioning (its PDO set-up is gone): restart antiswayd";
  }
  if (status_.bus_state == drivers::BusState::kBusOff ||
      status_.bus_state == drivers::BusState::kDown) {
    return "the CAN bus is still bus-off or down";
  }
  if (!in.inclinometer_healthy &&
      (!fallback_present_ ||
       config_.on_inclinometer_fault == InclinometerFaultReaction::kControlledStop)) {
    return "the inclinometer still fails";
  }
  return nullptr;
}

FaultResetAnswer FaultMonitor::answer_fault_reset(const char* refused, bool inclinometer_healthy) {
  FaultResetAnswer a;
  if (refused) {
    ++status_.fault_resets_refused;
    status_.last_fault_reset = refused;
    a.text = refused;
    if (refused == kDrivePreOperational) {
      a.decision.send_nmt_start = true;
      a.decision.nmt_start_node = config_.drive_node;
    }
    return a;
  }
  ++status_.fault_resets_accepted;
  status_.last_fault_reset = "accepted: enabling the drive again";
  a.accepted = true;
  a.text = status_.last_fault_reset;
  if (inclinometer_healthy) {
    status_.inclinometer_failed = false;
    status_.inclinometer_reason = "";
    a.inclinometer_cleared = true;
  }
  buttons_armed_ = false;  // a button held through the fault does not start the cart
  // Nodes that dropped to pre-operational on the master's lost heartbeat (CiA 301 0x1029)
  // process PDOs again; for operational nodes the command changes nothing.
  a.decision.send_nmt_start = true;
  a.decision.nmt_start_node = 0;
  return a;
}

FaultResetAnswer FaultMonitor::answer_inclinometer_reset(bool ready, const FaultResetInputs& in) {
  FaultResetAnswer a;
  const char* refused = nullptr;
  if (!ready) {
    refused =
        "the crane is not at rest in ready: reset the inclinometer once the cart has stopped "
        "(no switch from the open-loop fallback to closed loop in motion)";
  } else if (!in.inclinometer_healthy || in.inclinometer_heartbeat_missing) {
    refused = inclinometer_unhealthy_reason(in);
  }
  if (refused) {
    ++status_.fault_resets_refused;
    status_.last_fault_reset = refused;
    a.text = refused;
    return a;
  }
  ++status_.fault_resets_accepted;
  status_.last_fault_reset = "accepted: the inclinometer is healthy again: sway feedback back";
  a.accepted = true;
  a.text = status_.last_fault_reset;
  status_.inclinometer_failed = false;
  status_.inclinometer_reason = "";
  a.inclinometer_cleared = true;
  return a;
}

}  // namespace antisway::core
