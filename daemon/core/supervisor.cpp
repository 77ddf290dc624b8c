#include "daemon/core/supervisor.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace antisway::core {

namespace cia402 = drivers::cia402;
namespace cw = drivers::cia402::controlword;

const char* to_string(SupervisorState state) {
  switch (state) {
    case SupervisorState::kStartUp:
      return "start-up";
    case SupervisorState::kCommissioning:
      return "commissioning";
    case SupervisorState::kReady:
      return "ready";
    case SupervisorState::kOperating:
      return "operating";
    case SupervisorState::kStopping:
      return "stopping";
    case SupervisorState::kStopped:
      return "stopped";
    case SupervisorState::kFault:
      return "fault";
    case SupervisorState::kJogging:
      return "jogging";
  }
  return "unknown";
}

const char* to_string(StopPhase phase) {
  switch (phase) {
    case StopPhase::kNone:
      return "none";
    case StopPhase::kControlled:
      return "controlled";
    case StopPhase::kQuickStop:
      return "quick stop";
    case StopPhase::kDisabling:
      return "disabling";
  }
  return "unknown";
}

namespace {

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

void require_positive(double value, const char* name) {
  if (!(value > 0.0)) {
    throw std::invalid_argument(std::string("SupervisorConfig.") + name + " must be > 0");
  }
}

}  // namespace

Supervisor::Supervisor(const SupervisorConfig& config, EventSink* events)
    : config_(config), events_(events), sequencer_(config.enable) {
  std::snprintf(enabled_reason_.data(), enabled_reason_.size(), "drive in %s",
                cia402::to_string(cia402::State::kOperationEnabled));
  require_positive(config.at_rest_velocity_mps, "at_rest_velocity_mps");
  require_positive(config.at_rest_sway_amplitude_rad, "at_rest_sway_amplitude_rad");
  require_positive(config.pendulum_omega_rad_s, "pendulum_omega_rad_s");
  require_positive(config.at_rest_hold_s, "at_rest_hold_s");
  require_positive(config.stop_timeout_s, "stop_timeout_s");
  require_positive(config.disable_timeout_s, "disable_timeout_s");
  require_positive(config.quick_stop_timeout_s, "quick_stop_timeout_s");
  require_positive(config.plan_expired_quick_stop_s, "plan_expired_quick_stop_s");
  require_positive(config.fault_quick_stop_timeout_s, "fault_quick_stop_timeout_s");
}

const char* Supervisor::wait_reason(const char* fallback, const char* what, double timeout_s,
                                    const SupervisorTick& in, const char* then) {
  return texts_.compose(fallback, [&](char* out, std::size_t size) {
    char last[64];
    cia402::format_statusword(last, sizeof last,
                              in.have_drive_status ? std::optional(in.statusword) : std::nullopt);
    std::snprintf(out, size, "%s within %g s (%s)%s", what, timeout_s, last, then);
  });
}

void Supervisor::enter(SupervisorState next, std::int64_t now_ns, const char* reason) {
  if (next == state_) return;
  if (next == SupervisorState::kStopped && fault_after_stop_) {
    next = SupervisorState::kFault;  // the stop is over: now the fault that asked for it
    reason = fault_after_stop_;
  }
  if (next == SupervisorState::kFault) fault_after_stop_ = nullptr;
  CoreEvent e;
  e.time_ns = now_ns;
  e.kind = next == SupervisorState::kFault ? EventKind::kFault : EventKind::kStateChange;
  e.from = static_cast<std::uint8_t>(state_);
  e.to = static_cast<std::uint8_t>(next);
  e.reason = reason;
  if (events_) events_->push(e);
  state_ = next;
  last_reason_ = reason;
  last_transition_ns_ = now_ns;
  ++transitions_;
  stop_phase_ = next == SupervisorState::kStopping ? StopPhase::kControlled : StopPhase::kNone;
  phase_since_ns_ = now_ns;
  plan_missing_ = false;
  if (next == SupervisorState::kFault) fault_since_ns_ = now_ns;
}

void Supervisor::enter_stop_phase(StopPhase phase, std::int64_t now_ns, const char* reason) {
  if (phase == stop_phase_) return;
  CoreEvent e;
  e.time_ns = now_ns;
  e.kind = EventKind::kStateChange;
  e.from = e.to = static_cast<std::uint8_t>(SupervisorState::kStopping);
  e.code = static_cast<std::uint32_t>(phase);
  e.reason = reason;
  if (events_) events_->push(e);
  stop_phase_ = phase;
  phase_since_ns_ = now_ns;
  last_reason_ = reason;
  last_transition_ns_ = now_ns;
  ++transitions_;
}

void Supervisor::begin_commissioning(std::int64_t now_ns) {
  if (state_ == SupervisorState::kStartUp) {
    enter(SupervisorState::kCommissioning, now_ns, "commissioning the nodes by SDO");
  }
}

void Supervisor::commissioning_finished(std::int64_t now_ns, bool ok, const char* reason) {
  if (state_ != SupervisorState::kCommissioning) return;
  if (!ok) {
    enter(SupervisorState::kFault, now_ns, reason);
    return;
  }
  commissioned_ = true;
  sequencer_.reset();  // its timeouts start with the loop's first step
}

void Supervisor::request_stop(std::int64_t now_ns, const char* reason) {
  CoreEvent e;
  e.time_ns = now_ns;
  e.kind = EventKind::kStopRequest;
  e.reason = reason;
  switch (state_) {
    case SupervisorState::kReady:
    case SupervisorState::kOperating:
    case SupervisorState::kJogging:
      if (events_) events_->push(e);
      enter(SupervisorState::kStopping, now_ns, reason);
      break;
    case SupervisorState::kStartUp:
    case SupervisorState::kCommissioning:
      // Nothing moves yet: no ramp needed, the drive is (kept) disabled.
      if (events_) events_->push(e);
      enter(SupervisorState::kStopped, now_ns, reason);
      break;
    case SupervisorState::kStopping:
    case SupervisorState::kStopped:
    case SupervisorState::kFault:
      break;
  }
}

void Supervisor::fault(std::int64_t now_ns, const char* reason) {
  enter(SupervisorState::kFault, now_ns, reason);
}

void Supervisor::fault_after_stop(std::int64_t now_ns, const char* reason) {
  switch (state_) {
    case SupervisorState::kReady:
    case SupervisorState::kOperating:
    case SupervisorState::kJogging:
      fault_after_stop_ = reason;
      request_stop(now_ns, reason);
      return;
    case SupervisorState::kStopping:
      fault_after_stop_ = reason;
      return;
    default:
      fault(now_ns, reason);
  }
}

void Supervisor::force_not_finite(std::int64_t now_ns) {
  nonfinite_this_tick_ = true;
  ++nonfinite_ticks_;
  if (state_ == SupervisorState::kReady || state_ == SupervisorState::kOperating ||
      state_ == SupervisorState::kJogging) {
    request_stop(now_ns, "non-finite force command");
  } else if (state_ == SupervisorState::kStopping && stop_phase_ == StopPhase::kControlled &&
             nonfinite_ticks_ > config_.max_nonfinite_ticks_in_stop) {
    enter_stop_phase(StopPhase::kQuickStop, now_ns, "force stays non-finite: drive quick stop");
  }
}

bool Supervisor::operator_fault_reset(std::int64_t now_ns, const char*& refused_reason) {
  if (state_ != SupervisorState::kFault && state_ != SupervisorState::kStopped) {
    refused_reason = "no fault to reset: the supervisor is neither in fault nor stopped";
    return false;
  }
  if (!commissioned_) {
    refused_reason = "the nodes were never commissioned: restart antiswayd";
    return false;
  }
  sequencer_.reset();  // the enable timeouts start again
  resting_ = false;
  enter(SupervisorState::kCommissioning, now_ns, "operator fault reset: enabling the drive again");
  return true;
}

bool Supervisor::begin_jog(std::int64_t now_ns, const char*& refused_reason) {
  if (state_ != SupervisorState::kReady) {
    refused_reason =
        "the supervisor is not ready (drive enabled, crane at rest, no button pressed)";
    return false;
  }
  enter(SupervisorState::kJogging, now_ns, "bring-up jog: anti-sway off");
  return true;
}

void Supervisor::end_jog(std::int64_t now_ns, const char* reason, bool quick_stop) {
  if (state_ != SupervisorState::kJogging) return;
  if (!quick_stop) {
    enter(SupervisorState::kReady, now_ns, reason);
    return;
  }
  enter(SupervisorState::kStopping, now_ns, reason);
  enter_stop_phase(StopPhase::kQuickStop, now_ns, reason);
}

std::uint16_t Supervisor::fault_controlword(const SupervisorTick& in) const {
  if (!in.have_drive_status) return cw::kDisableVoltage;
  const cia402::State drive = cia402::decode_state(in.statusword);
  const bool quick_stop_over =
      in.now_ns - fault_since_ns_ > to_ns(config_.fault_quick_stop_timeout_s);
  if (drive == cia402::State::kOperationEnabled && !quick_stop_over) return cw::kQuickStop;
  if (drive == cia402::State::kQuickStopActive && !quick_stop_over &&
      std::abs(in.cart_velocity_mps) >= config_.at_rest_velocity_mps) {
    return cw::kQuickStop;
  }
  return cw::kDisableVoltage;
}

bool Supervisor::at_rest(const SupervisorTick& in) {
  if (in.scheme_at_rest) {
    // The scheme's rule has its own hold time (antisway: antisway.at_rest.hold_after_s).
    resting_ = *in.scheme_at_rest && std::abs(in.cart_velocity_mps) < config_.at_rest_velocity_mps;
    return resting_;
  }
  const double omega =
      in.pendulum_omega_rad_s > 0.0 ? in.pendulum_omega_rad_s : config_.pendulum_omega_rad_s;
  const double amplitude = std::hypot(in.theta_rad, in.theta_dot_rad_s / omega);
  const bool now_at_rest = std::abs(in.cart_velocity_mps) < config_.at_rest_velocity_mps &&
                           amplitude < config_.at_rest_sway_amplitude_rad;
  if (!now_at_rest) {
    resting_ = false;
    return false;
  }
  if (!resting_) {
    resting_ = true;
    rest_since_ns_ = in.now_ns;
  }
  return in.now_ns - rest_since_ns_ >= to_ns(config_.at_rest_hold_s);
}

bool Supervisor::drive_failed(const SupervisorTick& in, bool enabled_expected) {
  if (!in.have_drive_status) return false;
  if (cia402::has_fault(in.statusword)) {
    enter(SupervisorState::kFault, in.now_ns, "drive reports a fault (statusword bit 3)");
    return true;
  }
  if (enabled_expected && cia402::decode_state(in.statusword) != cia402::State::kOperationEnabled) {
    const char* reason =
        texts_.compose("drive left Operation enabled", [&](char* out, std::size_t size) {
          char last[64];
          cia402::format_statusword(last, sizeof last, in.statusword);
          std::snprintf(out, size, "drive left %s (%s)",
                        cia402::to_string(cia402::State::kOperationEnabled), last);
        });
    enter(SupervisorState::kFault, in.now_ns, reason);
    return true;
  }
  return false;
}

SupervisorCommand Supervisor::step_commissioning(const SupervisorTick& in) {
  SupervisorCommand c;
  c.cyclic = commissioned_;
  c.controlword = cw::kDisableVoltage;
  if (!commissioned_) return c;
  const cia402::EnableSequencer::Step s = sequencer_.next(
      in.now_ns, in.have_drive_status ? std::optional(in.statusword) : std::nullopt);
  c.controlword = s.controlword;
  if (s.progress == cia402::EnableSequencer::Progress::kOperationEnabled) {
    enter(SupervisorState::kReady, in.now_ns, enabled_reason_.data());
  } else if (s.progress == cia402::EnableSequencer::Progress::kFailed) {
    const char* reason = texts_.compose(
        "drive did not complete the enable sequence", [&](char* out, std::size_t size) {
          cia402::format_failure(out, size, sequencer_.failure(),
                                 sequencer_.options().max_fault_resets);
        });
    enter(SupervisorState::kFault, in.now_ns, reason);
  }
  return c;
}

SupervisorCommand Supervisor::step_stopping(const SupervisorTick& in) {
  const bool rest = at_rest(in);
  if (in.have_drive_status && cia402::has_fault(in.statusword)) {
    enter(SupervisorState::kFault, in.now_ns, "drive reports a fault (statusword bit 3)");
    return {};
  }
  const cia402::State drive = cia402::decode_state(in.statusword);
  const std::int64_t in_phase_ns = in.now_ns - phase_since_ns_;
  if (stop_phase_ == StopPhase::kControlled) {
    if (drive_failed(in, true)) return {};
    if (in.plan_expired) {
      if (!plan_missing_) {
        plan_missing_ = true;
        plan_missing_since_ns_ = in.now_ns;
      }
      if (in.now_ns - plan_missing_since_ns_ >= to_ns(config_.plan_expired_quick_stop_s)) {
        enter_stop_phase(StopPhase::kQuickStop, in.now_ns,
                         "no MPC plan while stopping: drive quick stop");
      }
    } else {
      plan_missing_ = false;
    }
    if (stop_phase_ == StopPhase::kControlled) {
      if (rest) {
        enter_stop_phase(StopPhase::kDisabling, in.now_ns, "cart and sway at rest: disabling");
      } else if (in_phase_ns > to_ns(config_.stop_timeout_s)) {
        enter_stop_phase(StopPhase::kQuickStop, in.now_ns,
                         "not at rest within the stop timeout: drive quick stop");
      }
    }
  } else if (stop_phase_ == StopPhase::kQuickStop) {
    if (drive == cia402::State::kSwitchOnDisabled) {
      enter(SupervisorState::kStopped, in.now_ns, "quick stop ended: drive disabled");
    } else if (drive == cia402::State::kQuickStopActive &&
               std::abs(in.cart_velocity_mps) < config_.at_rest_velocity_mps) {
      enter_stop_phase(StopPhase::kDisabling, in.now_ns, "quick stop done: disabling");
    } else if (in_phase_ns >= to_ns(config_.quick_stop_timeout_s)) {
      enter_stop_phase(
          StopPhase::kDisabling, in.now_ns,
          wait_reason("quick stop not done in time: disabling", "drive did not end its quick stop",
                      config_.quick_stop_timeout_s, in, ": disabling voltage"));
    }
  } else if (stop_phase_ == StopPhase::kDisabling) {
    if (in.have_drive_status && drive != cia402::State::kOperationEnabled &&
        drive != cia402::State::kQuickStopActive) {
      enter(SupervisorState::kStopped, in.now_ns, "drive disabled at rest");
    } else if (in_phase_ns >= to_ns(config_.disable_timeout_s)) {
      char what[64];
      std::snprintf(what, sizeof what, "drive did not reach '%s'",
                    cia402::to_string(cia402::State::kSwitchOnDisabled));
      enter(SupervisorState::kFault, in.now_ns,
            wait_reason("drive did not disable", what, config_.disable_timeout_s, in));
    }
  }
  return {};
}

SupervisorCommand Supervisor::step(const SupervisorTick& in) {
  if (!nonfinite_this_tick_) nonfinite_ticks_ = 0;
  nonfinite_this_tick_ = false;
  SupervisorCommand sequencer_command;
  switch (state_) {
    case SupervisorState::kStartUp:
      break;
    case SupervisorState::kCommissioning:
      sequencer_command = step_commissioning(in);
      break;
    case SupervisorState::kReady:
    case SupervisorState::kOperating: {
      const bool rest = at_rest(in);
      if (drive_failed(in, true)) break;
      if (in.plan_expired) {
        request_stop(in.now_ns, "no usable MPC plan");
        break;
      }
      if (state_ == SupervisorState::kReady && in.button_pressed) {
        enter(SupervisorState::kOperating, in.now_ns, "operator button pressed");
      } else if (state_ == SupervisorState::kOperating && !in.button_pressed && rest) {
        enter(SupervisorState::kReady, in.now_ns, "buttons released and crane at rest");
      }
      break;
    }
    case SupervisorState::kJogging:
      drive_failed(in, true);
      break;
    case SupervisorState::kStopping:
      step_stopping(in);
      break;
    case SupervisorState::kStopped:
    case SupervisorState::kFault:
      break;
  }

  SupervisorCommand c;
  c.state = state_;
  c.cyclic = commissioned_;
  switch (state_) {
    case SupervisorState::kStartUp:
      c.cyclic = false;
      break;
    case SupervisorState::kCommissioning:
      c.controlword = sequencer_command.controlword;
      break;
    case SupervisorState::kReady:
      c.run_scheme = true;
      c.controlword = cw::kEnableOperation;
      break;
    case SupervisorState::kOperating:
      c.run_scheme = true;
      c.operator_reference = true;
      c.controlword = cw::kEnableOperation;
      break;
    case SupervisorState::kStopping:
      if (stop_phase_ == StopPhase::kControlled) {
        c.run_scheme = true;
        c.controlword = cw::kEnableOperation;
      } else if (stop_phase_ == StopPhase::kQuickStop) {
        c.controlword = cw::kQuickStop;
      } else {
        c.controlword = cw::kDisableVoltage;
      }
      break;
    case SupervisorState::kStopped:
      c.controlword = cw::kDisableVoltage;
      break;
    case SupervisorState::kFault:
      c.controlword = fault_controlword(in);
      break;
    case SupervisorState::kJogging:
      c.jog = true;
      c.controlword = cw::kEnableOperation;
      break;
  }
  // On the tick that enters Ready the sequencer's last command is Enable operation already.
  return c;
}

}  // namespace antisway::core
