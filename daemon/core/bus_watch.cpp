#include "daemon/core/bus_watch.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::core {

namespace {

using drivers::BusState;

std::int64_t positive_ns(double seconds, const char* field) {
  if (!std::isfinite(seconds) || seconds <= 0.0 || seconds > 1e6) {
    throw std::invalid_argument(std::string("BusWatchConfig.") + field +
                                " must be a finite time > 0 and <= 1e6 s, got " +
                                std::to_string(seconds));
  }
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

bool off(BusState s) { return s == BusState::kBusOff || s == BusState::kDown; }

const char* state_text(BusState s) {
  switch (s) {
    case BusState::kErrorActive:
      return "CAN error-active";
    case BusState::kErrorWarning:
      return "CAN error-warning";
    case BusState::kErrorPassive:
      return "CAN error-passive";
    case BusState::kBusOff:
      return "CAN bus-off";
    case BusState::kDown:
      return "CAN interface down";
  }
  return "CAN state unknown";
}

}  // namespace

const char* to_string(BusAction action) {
  switch (action) {
    case BusAction::kNone:
      return "none";
    case BusAction::kControlledStop:
      return "controlled stop";
    case BusAction::kFault:
      return "fault";
    case BusAction::kAttemptRecovery:
      return "attempt recovery";
    case BusAction::kRecovered:
      return "recovered";
  }
  return "unknown";
}

BusWatch::BusWatch(const BusWatchConfig& config)
    : traffic_window_ns_(positive_ns(config.traffic_window_s, "traffic_window_s")),
      first_recovery_ns_(positive_ns(config.first_recovery_s, "first_recovery_s")),
      max_recovery_ns_(positive_ns(config.max_recovery_s, "max_recovery_s")) {
  if (config.max_recovery_s < config.first_recovery_s) {
    throw std::invalid_argument(
        "BusWatchConfig.max_recovery_s (" + std::to_string(config.max_recovery_s) +
        " s) must be >= first_recovery_s (" + std::to_string(config.first_recovery_s) + " s)");
  }
}

BusAction BusWatch::update(std::int64_t now_ns, BusState state,
                           std::uint64_t frames_received_total) {
  if (!have_baseline_) {
    have_baseline_ = true;
  } else if (frames_received_total != frames_seen_) {
    have_traffic_ = true;
    last_traffic_ns_ = now_ns;
  }
  frames_seen_ = frames_received_total;
  const bool traffic = have_traffic_ && now_ns - last_traffic_ns_ <= traffic_window_ns_;
  state_changed_ = state != state_;
  const BusAction action = on_state(now_ns, state, traffic);
  state_ = state;
  return action;
}

BusAction BusWatch::on_state(std::int64_t now_ns, BusState state, bool traffic) {
  const BusState before = state_;
  if (off(state)) {
    if (!off_) {
      off_ = true;
      recovery_pending_ = true;
      recovery_attempts_ = 0;
      recovery_interval_ns_ = first_recovery_ns_;
      next_recovery_ns_ = now_ns + first_recovery_ns_;
      reason_ = state == BusState::kBusOff ? "CAN bus-off: fault" : "CAN interface down: fault";
      return BusAction::kFault;
    }
    if (now_ns >= next_recovery_ns_) {
      ++recovery_attempts_;
      ++total_recovery_attempts_;
      recovery_interval_ns_ = std::min(2 * recovery_interval_ns_, max_recovery_ns_);
      next_recovery_ns_ = now_ns + recovery_interval_ns_;
      reason_ = state == BusState::kBusOff ? "CAN bus-off: automatic recovery attempt"
                                           : "CAN interface down: automatic recovery attempt";
      return BusAction::kAttemptRecovery;
    }
    reason_ = state_text(state);
    return BusAction::kNone;
  }
  off_ = false;  // the controller is on the bus again: no more restarts

  if (state == BusState::kErrorPassive) {
    if (before != BusState::kErrorPassive) {
      if (recovery_pending_) {
        // Back from bus-off, but only as far as error-passive: still faulted, nothing to stop.
        reason_ = "CAN error-passive after bus-off: still faulted";
        passive_faulted_ = true;
        return BusAction::kNone;
      }
      passive_faulted_ = !traffic;
      if (traffic) {
        reason_ = "CAN error-passive, bus still carries frames: controlled stop";
        return BusAction::kControlledStop;
      }
      reason_ = "CAN error-passive, no frame received within the traffic window: fault";
      return BusAction::kFault;
    }
    if (!traffic && !passive_faulted_) {
      passive_faulted_ = true;
      reason_ = "CAN error-passive and the bus fell silent: fault";
      return BusAction::kFault;
    }
    reason_ = state_text(state);
    return BusAction::kNone;
  }

  // error-active or error-warning
  passive_faulted_ = false;
  if (recovery_pending_) {
    recovery_pending_ = false;
    reason_ = state == BusState::kErrorActive
                  ? "CAN back to error-active after bus-off/down: recovered"
                  : "CAN back to error-warning after bus-off/down: recovered";
    return BusAction::kRecovered;
  }
  reason_ = state_text(state);
  return BusAction::kNone;
}

}  // namespace antisway::core
