#include "daemon/core/rt_cycle.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>

#include "control/operator_reference.hpp"
#include "drivers/canopen/emcy.hpp"
#include "drivers/canopen/nmt.hpp"

namespace antisway::core {

namespace co = drivers::canopen;
namespace cia402 = drivers::cia402;

namespace {

// Exponential average over about 200 ticks (0.2 s at 1 kHz).
constexpr double kForceAverageWeight = 1.0 / 200.0;
// A fault reset needs the drive's statusword of the last few cycles.
constexpr std::int64_t kFreshStatusNs = 50'000'000;

drivers::Cia402Drive make_drive(const RtCycleConfig& c, const control::ControllerScheme& scheme) {
  if (c.drive.mode == cia402::Mode::kCyclicSynchronousVelocity &&
      scheme.kind() == control::SchemeKind::kMpc) {
    throw std::invalid_argument(
        "velocity mode (CSV) needs a scheme with a velocity loop; the standard MPC scheme "
        "commands a force: use torque mode (CST)");
  }
  return drivers::Cia402Drive(c.drive);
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

RtCycle::RtCycle(const RtCycleConfig& config, drivers::CanBus& bus,
                 control::ControllerScheme& scheme, control::StateEstimator& estimator,
                 Supervisor& supervisor, SnapshotSink& snapshots, PlanSource& plans,
                 EventSink& events, drivers::OperatorInputs* external_buttons)
    : config_(config),
      bus_(bus),
      scheme_(scheme),
      estimator_(&estimator),
      supervisor_(supervisor),
      snapshots_(snapshots),
      plans_(plans),
      events_(events),
      external_buttons_(external_buttons),
      drive_(make_drive(config, scheme)),
      inclinometer_(config.inclinometer),
      inputs_(config.inputs),
      sync_(config.sync_counter_overflow),
      master_heartbeat_(config.master_node, config.master_heartbeat_period_ns),
      plan_selector_(config.plan),
      inclinometer_watch_(config.inclinometer_watch),
      rope_(config.rope),
      bus_watch_(config.bus_watch),
      tx_(config.tx_retry_capacity),
      sync_answers_(config.feedback_forgive_ticks) {
  for (const HeartbeatWatchEntry& w : config.heartbeat_watches) {
    heartbeats_.watch(w.node, w.timeout_ns);
  }
  h_.rope_configured_m = config.rope.nominal_length_m;
  h_.rope_filter_m = config.rope.nominal_length_m;
}

void RtCycle::set_fallback(control::FallbackScheme* fallback) {
  fallback_ = fallback;
  if (fallback_) fallback_->reset(control::State::Zero());
}

void RtCycle::push(EventKind kind, std::int64_t now_ns, const char* reason, std::uint32_t code,
                   std::uint8_t node, double a, double b) noexcept {
  CoreEvent e;
  e.time_ns = now_ns;
  e.kind = kind;
  e.reason = reason;
  e.code = code;
  e.node = node;
  e.value_a = a;
  e.value_b = b;
  events_.push(e);
}

void RtCycle::note_overrun(std::int64_t now_ns, std::uint64_t missed_periods,
                           std::int64_t late_ns) {
  push(EventKind::kOverrun, now_ns, "tick started late", 0, 0, static_cast<double>(missed_periods),
       static_cast<double>(late_ns));
}

void RtCycle::on_heartbeat_event(const co::HeartbeatEvent& e, std::int64_t now_ns) {
  push(EventKind::kHeartbeat, now_ns, co::to_string(e.kind), static_cast<std::uint32_t>(e.kind),
       e.node, e.state ? static_cast<double>(*e.state) : -1.0);
  if (!supervisor_.commissioned()) return;
  const bool is_drive = e.node == drive_.node();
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
  const bool is_io = !external_buttons_ && e.node == config_.inputs.node;
  if (is_io && e.kind == co::HeartbeatEventKind::kRecovered) io_lost_ = false;  // then re-arm
  if (!lost && !rebooted && !left_operational) return;
  if (left_operational && *e.state == co::NmtState::kPreOperational) {
    // CiA 301 0x1029: a node drops to pre-operational on a communication error (e.g. the
    // master's heartbeat missing during a bus-off). The master starts it again so that its
    // PDOs flow; the fault below stays latched until the operator's reset.
    send(co::nmt_command_frame(co::NmtCommand::kStart, e.node), now_ns);
  }
  if (is_drive) {
    if (rebooted) drive_rebooted_ = true;
    supervisor_.fault(now_ns, lost       ? "drive heartbeat lost"
                              : rebooted ? "drive rebooted (boot-up message)"
                                         : "drive left NMT operational");
  } else if (e.node == config_.inclinometer.node) {
    inclinometer_failed(now_ns, lost       ? "inclinometer heartbeat lost"
                                : rebooted ? "inclinometer rebooted (boot-up message)"
                                           : "inclinometer left NMT operational");
  } else if (is_io) {
    io_lost_ = true;
    lose_buttons(now_ns, lost       ? "I/O module heartbeat lost"
                         : rebooted ? "I/O module rebooted (boot-up message)"
                                    : "I/O module left NMT operational");
  } else {
    supervisor_.request_stop(now_ns, lost       ? "heartbeat of a watched node lost"
                                     : rebooted ? "a watched node rebooted"
                                                : "a watched node left NMT operational");
  }
}

void RtCycle::inclinometer_failed(std::int64_t now_ns, const char* reason) {
  if (h_.inclinometer_failed) return;
  h_.inclinometer_failed = true;
  h_.inclinometer_reason = reason;
  if (fallback_) fallback_pending_ = reason;
  if (!fallback_ || config_.on_inclinometer_fault == InclinometerFaultReaction::kControlledStop) {
    supervisor_.request_stop(now_ns, reason);
  }
}

void RtCycle::lose_buttons(std::int64_t now_ns, const char* reason) {
  buttons_armed_ = false;
  if (h_.buttons_lost) return;
  h_.buttons_lost = true;
  h_.buttons_reason = reason;
  push(EventKind::kButtonsLost, now_ns, reason);
}

drivers::ButtonState RtCycle::read_buttons(std::uint64_t now) {
  const auto now_ns = static_cast<std::int64_t>(now);
  drivers::OperatorInputs& source =
      external_buttons_ ? *external_buttons_ : static_cast<drivers::OperatorInputs&>(inputs_);
  drivers::ButtonState b = source.update(now);
  const drivers::InputHealth health = source.health();
  if (io_lost_) return {};  // lose_buttons() ran when the module's heartbeat said so
  if (health != drivers::InputHealth::kOk) {
    // No data yet at start-up is not a loss; anything after the buttons were armed is.
    if (buttons_armed_) {
      lose_buttons(now_ns, health == drivers::InputHealth::kStale
                               ? "button inputs stale (no PDO or sample in time)"
                           : health == drivers::InputHealth::kReadError
                               ? "button inputs read error"
                               : "button inputs have no data");
    }
    return {};
  }
  if (source.both_pressed()) {  // update() reads both as neither
    ++counters_.both_buttons_ticks;
    if (!both_pressed_) {
      push(EventKind::kButtonsLost, now_ns, "both buttons pressed at once: read as released");
    }
    both_pressed_ = true;
    buttons_armed_ = false;  // both released first, then a single button counts again
    return {};
  }
  both_pressed_ = false;
  if (!buttons_armed_) {
    // Presses count again only after both buttons were seen released (a button held while
    // the inputs were away, or at start-up, does not start the cart).
    if (b.forward || b.backward) return {};
    buttons_armed_ = true;
    h_.buttons_lost = false;
    h_.buttons_reason = "";
  }
  return b;
}

void RtCycle::watch_bus(std::int64_t now_ns) {
  const BusAction action = bus_watch_.update(now_ns, bus_.state(), counters_.frames_received);
  h_.bus_state = bus_watch_.state();
  h_.bus_recovery_attempts = bus_watch_.recovery_attempts();
  const char* reason = bus_watch_.reason();
  switch (action) {
    case BusAction::kNone:
      return;
    case BusAction::kControlledStop:
      h_.bus_reason = reason;
      push(EventKind::kBusState, now_ns, reason, static_cast<std::uint32_t>(h_.bus_state));
      supervisor_.request_stop(now_ns, reason);
      return;
    case BusAction::kFault:
      h_.bus_reason = reason;
      push(EventKind::kBusState, now_ns, reason, static_cast<std::uint32_t>(h_.bus_state));
      supervisor_.fault(now_ns, reason);
      return;
    case BusAction::kAttemptRecovery: {
      const drivers::RecoveryResult r = bus_.recover();
      push(EventKind::kBusRecovery, now_ns, r.detail, r.requested ? 1u : 0u, 0,
           static_cast<double>(h_.bus_recovery_attempts));
      return;
    }
    case BusAction::kRecovered:
      h_.bus_reason = reason;
      push(EventKind::kBusState, now_ns, reason, 0);
      // Nodes that dropped to pre-operational while the bus was off (their master heartbeat
      // consumer timed out) process PDOs again; the fault stays latched for the operator.
      send(co::nmt_command_frame(co::NmtCommand::kStart, 0), now_ns);
      return;
  }
}

void RtCycle::handle_fault_reset(std::int64_t now_ns) {
  if (!fault_reset_requested_.exchange(false, std::memory_order_relaxed)) return;
  const char* refused = nullptr;
  const drivers::InclinometerReading theta = inclinometer_.read(static_cast<std::uint64_t>(now_ns));
  const bool inclinometer_ok = theta.ok() && !inclinometer_watch_.frozen();
  const drivers::DriveFeedback& fb = drive_.feedback();
  const bool status_fresh =
      fb.have_status && now_ns - static_cast<std::int64_t>(fb.status_time_ns) < kFreshStatusNs;
  if (heartbeats_.status(drive_.node()).timed_out) {
    refused = "the drive's heartbeat is still missing";
  } else if (!status_fresh) {
    refused = "no fresh statusword from the drive (its PDOs are missing)";
  } else if (drive_rebooted_) {
    refused = "the drive rebooted since commissioning (its PDO set-up is gone): restart antiswayd";
  } else if (h_.bus_state == drivers::BusState::kBusOff ||
             h_.bus_state == drivers::BusState::kDown) {
    refused = "the CAN bus is still bus-off or down";
  } else if (!inclinometer_ok && (!fallback_ || config_.on_inclinometer_fault ==
                                                    InclinometerFaultReaction::kControlledStop)) {
    refused = "the inclinometer still fails";
  }
  if (!refused && supervisor_.operator_fault_reset(now_ns, refused)) {
    ++h_.fault_resets_accepted;
    h_.last_fault_reset = "accepted: enabling the drive again";
    push(EventKind::kFaultReset, now_ns, h_.last_fault_reset);
    if (inclinometer_ok) {
      h_.inclinometer_failed = false;
      h_.inclinometer_reason = "";
      h_.degraded = false;
      h_.degraded_reason = "";
      inclinometer_watch_.reset();
    } else if (h_.degraded) {
      h_.degraded = false;  // engaged again, at rest, on the first tick that runs a scheme
      fallback_pending_ = h_.inclinometer_reason;
    }
    restart_scheme_ = true;
    buttons_armed_ = false;  // a button held through the fault does not start the cart
    // Nodes that dropped to pre-operational on the master's lost heartbeat (CiA 301 0x1029)
    // process PDOs again; for operational nodes the command changes nothing.
    send(co::nmt_command_frame(co::NmtCommand::kStart, 0), now_ns);
    return;
  }
  ++h_.fault_resets_refused;
  h_.last_fault_reset = refused;
  push(EventKind::kFaultReset, now_ns, refused);
}

void RtCycle::publish_health() {
  const drivers::TxRetryCounters tc = tx_.counters();
  h_.tx_queued = tc.queued;
  h_.tx_retried = tc.retried_ok;
  h_.tx_dropped = tc.dropped;
  h_.rope_estimated_m = rope_.has_estimate() ? rope_.length_m() : 0.0;
  const auto heartbeat_of = [&](co::NodeId node) {
    CycleHealth::NodeHeartbeat n;
    const co::NodeHeartbeatStatus st = heartbeats_.status(node);
    if (st.seen && st.state) {
      n.nmt_state = static_cast<std::uint8_t>(*st.state);
      n.last_heartbeat_ns = st.last_heartbeat_ns;
    }
    return n;
  };
  h_.drive_heartbeat = heartbeat_of(drive_.node());
  h_.inclinometer_heartbeat = heartbeat_of(config_.inclinometer.node);
  if (!external_buttons_) h_.io_heartbeat = heartbeat_of(config_.inputs.node);
  health_.write(h_);
}

void RtCycle::dispatch(const drivers::CanFrame& frame, std::int64_t now_ns) {
  ++counters_.frames_received;
  const auto now = static_cast<std::uint64_t>(now_ns);
  if (!frame.extended && frame.id >= 0x701 && frame.id <= 0x77F) {
    if (auto e = heartbeats_.on_frame(frame, now)) on_heartbeat_event(*e, now_ns);
    return;
  }
  if (!frame.extended && frame.id >= 0x081 && frame.id <= 0x0FF) {
    const co::EmcyDecodeResult r = co::decode_emcy(frame);
    if (r.status != co::EmcyDecodeStatus::kOk) {
      ++counters_.malformed_frames;
      push(EventKind::kMalformedFrame, now_ns, r.reason, frame.id);
      return;
    }
    ++counters_.emcys;
    push(EventKind::kEmcy, now_ns, co::emcy_error_code_text(r.emcy.error_code), r.emcy.error_code,
         r.emcy.node, r.emcy.error_register);
    if (r.emcy.is_error_reset()) return;
    h_.last_emcy_code = r.emcy.error_code;
    h_.last_emcy_node = r.emcy.node;
    h_.last_emcy_text = co::emcy_error_code_text(r.emcy.error_code);
    if (!supervisor_.commissioned()) return;
    if (r.emcy.node == drive_.node()) {
      supervisor_.fault(now_ns, "EMCY from the drive");
    } else {
      supervisor_.request_stop(now_ns, "EMCY from a sensor node");
    }
    return;
  }
  switch (drive_.on_frame(frame, now)) {
    case drivers::DriveFrameStatus::kTpdo1:
      sync_answers_.answer(SyncAnswers::Channel::kTpdo1);
      return;
    case drivers::DriveFrameStatus::kTpdo2:
      sync_answers_.answer(SyncAnswers::Channel::kTpdo2);
      return;
    case drivers::DriveFrameStatus::kMalformed:
      ++counters_.malformed_frames;
      push(EventKind::kMalformedFrame, now_ns, "drive PDO of the wrong length or RTR", frame.id);
      return;
    case drivers::DriveFrameStatus::kNotForThisDrive:
      break;
  }
  switch (inclinometer_.on_frame(frame, now)) {
    case drivers::InclinometerFrameStatus::kSlope:
      theta_fresh_ = true;
      return;
    case drivers::InclinometerFrameStatus::kMalformed:
      ++counters_.malformed_frames;
      push(EventKind::kMalformedFrame, now_ns, "inclinometer PDO of the wrong length or RTR",
           frame.id);
      return;
    case drivers::InclinometerFrameStatus::kNotForThisDevice:
      break;
  }
  if (!external_buttons_) {
    switch (inputs_.on_frame(frame, now)) {
      case drivers::InputFrameStatus::kSample:
        return;
      case drivers::InputFrameStatus::kMalformed:
        ++counters_.malformed_frames;
        push(EventKind::kMalformedFrame, now_ns, "I/O module PDO of the wrong length or RTR",
             frame.id);
        return;
      case drivers::InputFrameStatus::kNotForThisDevice:
        break;
    }
  }
  ++counters_.unclaimed_frames;
}

void RtCycle::check_heartbeats(std::int64_t now_ns) {
  std::array<co::HeartbeatEvent, 4> events{};
  for (;;) {
    const std::size_t n =
        heartbeats_.check_timeouts(static_cast<std::uint64_t>(now_ns), std::span(events));
    for (std::size_t i = 0; i < n; ++i) on_heartbeat_event(events[i], now_ns);
    if (n < events.size()) break;
  }
}

void RtCycle::take_retuned_estimator() {
  if (estimator_handover_ == nullptr) return;
  double rope_m = 0.0;
  control::StateEstimator* fresh = estimator_handover_->take(estimator_, rope_m);
  if (fresh == nullptr) return;
  // take() made it adopt the estimate (same configuration but the rope: the same augmented
  // state, so that cannot throw) before it gave the old filter back.
  estimator_ = fresh;
  ++counters_.estimator_retunes;
  h_.rope_filter_m = rope_m;
  if (fallback_ != nullptr && !h_.degraded) fallback_->retune_rope(rope_m);
}

control::State RtCycle::estimate(std::int64_t now_ns) {
  const drivers::DriveFeedback& fb = drive_.feedback();
  const drivers::InclinometerReading theta = inclinometer_.read(static_cast<std::uint64_t>(now_ns));
  const bool sample = theta_fresh_ && theta.ok();
  theta_fresh_ = false;
  inclinometer_watch_.update(now_ns, sample, theta.angle_rad, fb.velocity_mps);
  // A failed inclinometer is not believed again before the operator's fault reset.
  const bool theta_usable = theta.ok() && !h_.inclinometer_failed && !inclinometer_watch_.frozen();
  const bool theta_new = sample && theta_usable;
  // The measured angle, not the estimate: the filter's prediction assumes the configured rope.
  if (theta_new) rope_.update(fb.velocity_mps, theta.angle_rad);
  // Whether the newest TPDO1 and TPDO2 answer the last SYNC, once per tick.
  const bool drive_current = sync_answers_.current();
  counters_.feedback_recounts = sync_answers_.forgiven();
  take_retuned_estimator();
  if (!estimate_started_) {
    if (!fb.have_status || !fb.have_position || !theta.ok()) return control::State::Zero();
    estimator_->reset(control::State(fb.position_m, fb.velocity_mps, theta.angle_rad, 0.0));
    estimate_started_ = true;
  } else {
    // The torque actual of the last TPDO2 is the force the drive applied over the period that
    // just ended (also when it limited, ramped or coasted); without it, the force the loop
    // commanded for that period.
    estimator_->predict(drive_current ? fb.force_n : last_force_n_);
    // A tick without both of the drive's TPDOs of the last SYNC predicts only: none new (late
    // or lost on the bus), or only an earlier SYNC's. An answer a period old taken for the
    // present is worse than none: its position is v T behind, which the filter (position noise
    // of micrometres) reads as a real error and turns into a jump of the velocity estimate. In
    // the loaded test VM, where the simulated drive's answers sometimes straddle two ticks, that
    // jump made the PID command full force back and forth at a steady 1 m/s.
    if (drive_current) {
      estimator_->correct(fb.position_m, fb.velocity_mps, theta.angle_rad, theta_new);
    } else {
      ++counters_.stale_feedback_ticks;
      counters_.old_feedback_ticks += sync_answers_.answered();
    }
  }
  control::State x = estimator_->state();
  if (!x.allFinite()) {
    ++counters_.estimator_resets;
    push(EventKind::kEstimatorReset, now_ns, "state estimate not finite: restarted");
    x = control::State(fb.position_m, fb.velocity_mps, theta.ok() ? theta.angle_rad : 0.0, 0.0);
    estimator_->reset(x);
  }
  if (config_.state_source == StateSource::kMeasured) {
    x[control::kCartPos] = fb.position_m;
    x[control::kCartVel] = fb.velocity_mps;
    if (theta_usable) x[control::kTheta] = theta.angle_rad;
  }
  return x;
}

void RtCycle::send(const drivers::CanFrame& frame, std::int64_t now_ns) {
  const drivers::SendResult r = tx_.send(bus_, frame);
  if (r == drivers::SendResult::kSent) {
    send_failing_ = false;
    return;
  }
  if (r == drivers::SendResult::kQueueFull) {
    if (!tx_full_reported_) {
      push(EventKind::kSendFailed, now_ns,
           "transmit queue full (ENOBUFS): the frame and the ones after it go out next tick",
           frame.id, 0, static_cast<double>(r));
    }
    tx_full_reported_ = true;
    return;
  }
  ++counters_.send_failures;
  // The first failure of a run is logged (a bus-off fails every frame of every tick); the
  // counter has them all.
  if (!send_failing_) {
    push(EventKind::kSendFailed, now_ns, "CAN send failed", frame.id, 0, static_cast<double>(r));
  }
  send_failing_ = true;
}

void RtCycle::tick(std::int64_t now_ns) {
  const auto now = static_cast<std::uint64_t>(now_ns);
  // 1. Frames, heartbeats, buttons.
  drivers::CanFrame frame;
  while (bus_.receive(frame)) dispatch(frame, now_ns);
  check_heartbeats(now_ns);
  watch_bus(now_ns);
  buttons_ = read_buttons(now);
  if (stop_requested_.exchange(false, std::memory_order_acquire)) {
    supervisor_.request_stop(now_ns, stop_reason_.load(std::memory_order_relaxed));
  }
  handle_fault_reset(now_ns);

  // 2. State.
  const control::State x = estimate(now_ns);
  const drivers::DriveFeedback& fb = drive_.feedback();
  const drivers::InclinometerReading theta = inclinometer_.read(now);
  if (estimate_started_ && supervisor_.commissioned() && !h_.inclinometer_failed) {
    if (!theta.ok()) {
      inclinometer_failed(now_ns, theta.status == drivers::InclinometerStatus::kStale
                                      ? "inclinometer stale (no slope PDO in time)"
                                      : "inclinometer out of range");
    } else if (inclinometer_watch_.frozen()) {
      inclinometer_failed(now_ns,
                          "inclinometer frozen (value unchanged while the cart accelerates)");
    }
  }

  // 3. Supervisor and reference.
  SupervisorTick in;
  in.now_ns = now_ns;
  in.have_drive_status = fb.have_status;
  in.statusword = fb.statusword;
  in.button_pressed = buttons_.forward || buttons_.backward;
  in.cart_velocity_mps = x[control::kCartVel];
  in.theta_rad = x[control::kTheta];
  in.theta_dot_rad_s = x[control::kThetaDot];
  in.plan_expired = last_plan_expired_ && !fallback_;  // with a fallback the loop stops on it
  // The scheme's at-rest rule from its last tick, while it is the one driving (the open-loop
  // fallback has none: the supervisor's own rule then).
  if (!h_.degraded && scheme_ran_) in.scheme_at_rest = scheme_.at_rest();
  const SupervisorCommand cmd = supervisor_.step(in);
  const double w = cmd.operator_reference
                       ? control::operator_reference(buttons_.forward, buttons_.backward,
                                                     config_.reference_speed_mps)
                       : 0.0;

  // 4. Snapshot out, plan in.
  StateSnapshot snap;
  snap.tick = tick_;
  snap.time_ns = now_ns;
  snap.estimate_valid = estimate_started_;
  for (int i = 0; i < 4; ++i) snap.state[static_cast<std::size_t>(i)] = x[i];
  snap.reference_mps = w;
  snap.force_n = last_force_n_;
  snap.force_disturbance_n = estimate_started_ ? estimator_->force_disturbance_n() : 0.0;
  snap.rope_length_m = rope_.length_m();
  snap.measured_position_m = fb.position_m;
  snap.measured_velocity_mps = fb.velocity_mps;
  snap.measured_theta_rad = theta.angle_rad;
  snap.theta_ok = theta.ok();
  snap.forward = buttons_.forward;
  snap.backward = buttons_.backward;
  snap.statusword = fb.statusword;
  snap.supervisor = cmd.state;
  snapshots_.publish(snap);

  SelectedPlan selected;
  if (scheme_.uses_mpc()) {
    PlanMessage message;
    if (plans_.take(message)) {
      if (plan_selector_.offer(message)) {
        ++counters_.plans_taken;
        counters_.late_plans_taken += tick_ > message.first_tick + 1;
      } else {
        push(EventKind::kPlanRejected, now_ns, control::to_string(message.status),
             static_cast<std::uint32_t>(message.status));
      }
    }
    selected = plan_selector_.select(tick_, x);
    if (selected.choice != last_plan_choice_) {
      if (selected.choice == PlanChoice::kShifted) {
        push(EventKind::kPlanShifted, now_ns, "running on the shifted previous plan", 0, 0,
             selected.shift_periods);
      } else if (selected.choice == PlanChoice::kExpired) {
        push(EventKind::kPlanExpired, now_ns, "no usable MPC plan", 0, 0,
             static_cast<double>(selected.age_ticks));
      }
      last_plan_choice_ = selected.choice;
    }
    counters_.shifted_plan_ticks += selected.choice == PlanChoice::kShifted;
    counters_.expired_plan_ticks += selected.choice == PlanChoice::kExpired;
    last_plan_expired_ = selected.choice == PlanChoice::kExpired;
    if (last_plan_expired_ && fallback_ && !h_.degraded && cmd.run_scheme && estimate_started_) {
      fallback_pending_ = "no usable MPC plan";
      supervisor_.request_stop(now_ns,
                               "no usable MPC plan: controlled stop on the open-loop fallback");
    }
  } else {
    static const control::MpcPlan kNoPlan{};
    selected.plan = &kNoPlan;
  }

  // 5. Controller.
  control::TickOutput out{0.0, 0.0, 0.0};
  if (cmd.run_scheme && estimate_started_) {
    if (fallback_pending_ && !h_.degraded) {
      // From where the cart is (the old scheme's reference may already be far ahead of it,
      // e.g. an MPC braking hard), with the force that held it lately (its 0.2 s average):
      // taking over the last force of such a transient would go on braking at that rate.
      const bool was_driving = !restart_scheme_;
      fallback_->engage(x, x[control::kCartVel], was_driving ? force_average_n_ : 0.0);
      h_.degraded = true;
      h_.degraded_reason = fallback_pending_;
      push(EventKind::kDegraded, now_ns, fallback_pending_);
      restart_scheme_ = false;
    }
    fallback_pending_ = nullptr;
    if (restart_scheme_) {
      scheme_.reset_loop(x);  // after a fault reset: at rest, from the measured state
      restart_scheme_ = false;
    }
    if (h_.degraded) {
      static const control::MpcPlan kNoFallbackPlan{};
      out = fallback_->tick(x, w, kNoFallbackPlan, 0);
      ++counters_.degraded_ticks;
    } else {
      scheme_.observe_disturbance_for_tick(estimator_->force_disturbance_n());
      out = scheme_.tick(x, w, *selected.plan, selected.substep);
      scheme_ran_ = true;
    }
  }

  // 6. Nothing non-finite goes to the bus.
  const bool csv = drive_.mode() == cia402::Mode::kCyclicSynchronousVelocity;
  double force = csv ? out.force_ff_n : out.force_n;
  double velocity = csv ? out.cart_velocity_reference_mps : 0.0;
  if (!cmd.run_scheme || !estimate_started_) velocity = 0.0;
  if (!std::isfinite(force) || !std::isfinite(velocity)) {
    ++counters_.nonfinite_caught;
    push(EventKind::kNonFiniteForce, now_ns, "non-finite set-point replaced before the bus", 0, 0,
         force, velocity);
    force = 0.0;
    velocity = fb.velocity_mps;  // CSV: no velocity step; the stop brings it down
    supervisor_.force_not_finite(now_ns);
  }

  // 7. Process data, SYNC, heartbeat.
  std::uint16_t controlword = cmd.controlword;
  output_.sent_process_data = false;
  if (tx_.pending() > 0) {
    const std::size_t resent = tx_.flush(bus_);
    if (resent > 0) {
      push(EventKind::kSendRetried, now_ns, "in their original order", 0, 0,
           static_cast<double>(resent));
    }
    if (tx_.pending() == 0) tx_full_reported_ = false;
  }
  if (cmd.cyclic) {
    drivers::CanFrame rpdo;
    drivers::CommandStatus status = drive_.encode_rpdo1(controlword, force, velocity, rpdo);
    if (status == drivers::CommandStatus::kNotANumber) {  // unreachable after the guard
      controlword = cia402::controlword::kQuickStop;
      force = velocity = 0.0;
      status = drive_.encode_rpdo1(controlword, 0.0, 0.0, rpdo);
    }
    const bool saturated = status == drivers::CommandStatus::kSaturated;
    if (saturated) ++counters_.saturated_setpoints;
    if (saturated && !last_saturated_) {
      push(EventKind::kSetpointSaturated, now_ns, "set-point clipped to its PDO type", rpdo.id, 0,
           force, velocity);
    }
    last_saturated_ = saturated;
    send(rpdo, now_ns);
    ++counters_.rpdo_sent;
    send(sync_.next_frame(), now_ns);
    sync_answers_.sync_sent();
    ++counters_.syncs_sent;
    output_.sent_process_data = true;
  }
  if (config_.master_heartbeat_period_ns > 0) {
    if (auto hb = master_heartbeat_.poll(now, co::NmtState::kOperational)) {
      send(*hb, now_ns);
      ++counters_.heartbeats_sent;
    }
  }

  output_.tick = tick_;
  output_.state = supervisor_.state();
  output_.controlword = controlword;
  output_.reference_mps = w;
  output_.force_n = force;
  output_.force_ff_n = std::isfinite(out.force_ff_n) ? out.force_ff_n : 0.0;
  output_.velocity_reference_mps = velocity;
  output_.plan = selected.choice;
  output_.substep = selected.substep;
  output_.state_used = x;
  last_force_n_ = force;
  if (cmd.run_scheme) {
    force_average_n_ += (force - force_average_n_) * kForceAverageWeight;
  } else {
    force_average_n_ = 0.0;
  }
  ++tick_;
  ++counters_.ticks;
  publish_health();
}

}  // namespace antisway::core
