#include "daemon/core/rt_cycle.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <stdexcept>

#include "control/operator_reference.hpp"
#include "drivers/canopen/emcy.hpp"
#include "drivers/canopen/frame_router.hpp"
#include "drivers/canopen/nmt.hpp"

namespace antisway::core {

namespace co = drivers::canopen;
namespace cia402 = drivers::cia402;

namespace {

// A velocity actual older than this is not judged by the speed guard.
constexpr std::int64_t kFreshFeedbackNs = 50'000'000;

drivers::Cia402Drive make_drive(const RtCycleConfig& c, const control::ControllerScheme& scheme) {
  if (c.drive.mode == cia402::Mode::kCyclicSynchronousVelocity &&
      scheme.kind() == control::SchemeKind::kMpc) {
    throw std::invalid_argument(
        "velocity mode (CSV) needs a scheme with a velocity loop; the standard MPC scheme "
        "commands a force: use torque mode (CST)");
  }
  return drivers::Cia402Drive(c.drive);
}

FaultMonitorConfig monitor_config(const RtCycleConfig& c, bool external_buttons) {
  return {c.drive.node, c.inclinometer.node, external_buttons ? co::NodeId{0} : c.inputs.node,
          c.on_inclinometer_fault, c.hoist ? c.hoist->drive.node : co::NodeId{0}};
}

JogConfig jog_config(const RtCycleConfig& c) {
  JogConfig j = c.jog;
  j.drive_mode = c.drive.mode;
  return j;
}

std::int64_t period_ns_of(const RtCycleConfig& c) {
  return std::max<std::int64_t>(1, std::llround(c.plan.substep_period_s * 1e9));
}

std::uint64_t drive_feedback_stale_after_ns(const RtCycleConfig& c) {
  return c.drive_feedback_stale_after_ns.value_or(
      static_cast<std::uint64_t>(RtCycleConfig::kDriveFeedbackStalePeriods * period_ns_of(c)));
}

AxisControllerConfig axis_config(const RtCycleConfig& c) {
  return {c.drive.mode,         c.state_source, c.plan,
          c.inclinometer_watch, c.rope,         c.feedback_forgive_ticks};
}

}  // namespace

RtCycle::RtCycle(const RtCycleConfig& config, drivers::CanBus& bus,
                 control::ControllerScheme& scheme, control::StateEstimator& estimator,
                 Supervisor& supervisor, SnapshotSink& snapshots, PlanSource& plans,
                 EventSink& events, drivers::OperatorInputs* external_buttons)
    : config_(config),
      bus_(bus),
      supervisor_(supervisor),
      events_(events),
      external_buttons_(external_buttons),
      drive_(make_drive(config, scheme)),
      inclinometer_(config.inclinometer),
      inputs_(config.inputs),
      sync_(config.sync_counter_overflow),
      master_heartbeat_(config.master_node, config.master_heartbeat_period_ns),
      bus_watch_(config.bus_watch),
      tx_(config.tx_retry_capacity),
      monitor_(monitor_config(config, external_buttons != nullptr)),
      axis_(axis_config(config), scheme, estimator, snapshots, plans),
      jog_(jog_config(config)),
      speed_guard_(config.speed_guard),
      drive_feedback_age_(drive_feedback_stale_after_ns(config),
                          static_cast<std::uint64_t>(period_ns_of(config))),
      period_ns_(period_ns_of(config)) {
  if (config.hoist) hoist_.emplace(*config.hoist);
  if (config.max_catch_up_periods < 1) {
    throw std::invalid_argument("RtCycleConfig.max_catch_up_periods must be >= 1");
  }
  for (const HeartbeatWatchEntry& w : config.heartbeat_watches) {
    heartbeats_.watch(w.node, w.timeout_ns);
  }
  h_.rope_configured_m = config.rope.nominal_length_m;
  h_.rope_filter_m = config.rope.nominal_length_m;
}

void RtCycle::set_fallback(control::FallbackScheme* fallback) {
  axis_.set_fallback(fallback);
  monitor_.set_fallback_present(fallback != nullptr);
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

// The fallback is armed before the stop is requested, so that the stop runs on it; the events
// keep the order of the rules (the NMT start's send failure, if any, before the fault).
void RtCycle::apply(const FaultDecision& d, std::int64_t now_ns) {
  if (d.send_nmt_start) {
    send(co::nmt_command_frame(co::NmtCommand::kStart, d.nmt_start_node), now_ns);
  }
  if (d.fault) supervisor_.fault(now_ns, d.fault);
  if (d.inclinometer_failed) axis_.request_fallback(d.inclinometer_failed);
  if (d.buttons_lost) push(EventKind::kButtonsLost, now_ns, d.buttons_lost);
  if (d.controlled_stop) supervisor_.request_stop(now_ns, d.controlled_stop);
  if (d.fault_after_stop) supervisor_.fault_after_stop(now_ns, d.fault_after_stop);
}

void RtCycle::on_heartbeat_event(const co::HeartbeatEvent& e, std::int64_t now_ns) {
  push(EventKind::kHeartbeat, now_ns, co::to_string(e.kind), static_cast<std::uint32_t>(e.kind),
       e.node, e.state ? static_cast<double>(*e.state) : -1.0);
  apply(monitor_.on_heartbeat(e, supervisor_.commissioned()), now_ns);
}

void RtCycle::on_emcy_frame(const drivers::CanFrame& frame, std::int64_t now_ns) {
  const co::EmcyDecodeResult r = co::decode_emcy(frame);
  if (r.status != co::EmcyDecodeStatus::kOk) {
    ++counters_.malformed_frames;
    push(EventKind::kMalformedFrame, now_ns, r.reason, frame.id);
    return;
  }
  ++counters_.emcys;
  push(EventKind::kEmcy, now_ns, co::emcy_error_code_text(r.emcy.error_code), r.emcy.error_code,
       r.emcy.node, r.emcy.error_register);
  apply(monitor_.on_emcy(r.emcy, supervisor_.commissioned()), now_ns);
}

void RtCycle::dispatch(const drivers::CanFrame& frame, std::int64_t now_ns) {
  ++counters_.frames_received;
  switch (co::route_frame(frame).service) {
    case co::FrameService::kErrorControl:
      if (auto e = heartbeats_.on_frame(frame, static_cast<std::uint64_t>(now_ns))) {
        on_heartbeat_event(*e, now_ns);
      }
      return;
    case co::FrameService::kEmcy:
      on_emcy_frame(frame, now_ns);
      return;
    default:  // PDOs (their COB-IDs are configurable) and everything else: the devices decide
      break;
  }
  if (!claimed_by_devices(frame, now_ns)) ++counters_.unclaimed_frames;
}

bool RtCycle::claimed_by_devices(const drivers::CanFrame& frame, std::int64_t now_ns) {
  const auto now = static_cast<std::uint64_t>(now_ns);
  const auto malformed = [&](const char* what) {
    ++counters_.malformed_frames;
    push(EventKind::kMalformedFrame, now_ns, what, frame.id);
    return true;
  };
  switch (drive_.on_frame(frame, now)) {
    case drivers::DriveFrameStatus::kTpdo1:
      axis_.drive_answered(SyncAnswers::Channel::kTpdo1);
      drive_feedback_age_.arrived(drive_.feedback().status_time_ns);
      return true;
    case drivers::DriveFrameStatus::kTpdo2:
      axis_.drive_answered(SyncAnswers::Channel::kTpdo2);
      return true;
    case drivers::DriveFrameStatus::kMalformed:
      return malformed("drive PDO of the wrong length or RTR");
    case drivers::DriveFrameStatus::kNotForThisDrive:
      break;
  }
  if (hoist_) {
    const std::uint64_t malformed_before = hoist_->malformed_frames();
    if (hoist_->on_frame(frame, now)) {
      if (hoist_->malformed_frames() != malformed_before) {
        return malformed("hoist drive PDO of the wrong length or RTR");
      }
      return true;
    }
  }
  switch (inclinometer_.on_frame(frame, now)) {
    case drivers::InclinometerFrameStatus::kSlope:
      axis_.slope_arrived();
      return true;
    case drivers::InclinometerFrameStatus::kMalformed:
      return malformed("inclinometer PDO of the wrong length or RTR");
    case drivers::InclinometerFrameStatus::kNotForThisDevice:
      break;
  }
  if (external_buttons_) return false;
  switch (inputs_.on_frame(frame, now)) {
    case drivers::InputFrameStatus::kSample:
      return true;
    case drivers::InputFrameStatus::kMalformed:
      return malformed("I/O module PDO of the wrong length or RTR");
    case drivers::InputFrameStatus::kNotForThisDevice:
      break;
  }
  return false;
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

void RtCycle::watch_bus(std::int64_t now_ns) {
  const BusAction action = bus_watch_.update(now_ns, bus_.state(), counters_.frames_received);
  h_.bus_recovery_attempts = bus_watch_.recovery_attempts();
  if (action == BusAction::kAttemptRecovery) {
    const drivers::RecoveryResult r = bus_.recover();
    push(EventKind::kBusRecovery, now_ns, r.detail, r.requested ? 1u : 0u, 0,
         static_cast<double>(h_.bus_recovery_attempts));
  }
  const FaultDecision d = monitor_.on_bus(action, bus_watch_.state(), bus_watch_.reason());
  if (d.bus_event) {
    const auto code = action == BusAction::kRecovered
                          ? 0u
                          : static_cast<std::uint32_t>(monitor_.status().bus_state);
    push(EventKind::kBusState, now_ns, monitor_.status().bus_reason, code);
  }
  apply(d, now_ns);
}

drivers::ButtonState RtCycle::read_buttons(std::uint64_t now) {
  drivers::OperatorInputs& source =
      external_buttons_ ? *external_buttons_ : static_cast<drivers::OperatorInputs&>(inputs_);
  ButtonInputs in;
  in.sample = source.update(now);
  in.health = source.health();
  in.both_pressed = source.both_pressed();  // update() reads both as neither
  const ButtonsDecision d = monitor_.on_buttons(in);
  const auto now_ns = static_cast<std::int64_t>(now);
  if (d.lost) push(EventKind::kButtonsLost, now_ns, d.lost);
  if (d.both_pressed) ++counters_.both_buttons_ticks;
  if (d.both_pressed_began) {
    push(EventKind::kButtonsLost, now_ns, "both buttons pressed at once: read as released");
  }
  return d.buttons;
}

void RtCycle::handle_fault_reset(std::int64_t now_ns) {
  if (!fault_reset_requested_.exchange(false, std::memory_order_relaxed)) return;
  const drivers::InclinometerReading theta = inclinometer_.read(static_cast<std::uint64_t>(now_ns));
  const drivers::DriveFeedback& fb = drive_.feedback();
  FaultResetInputs in;
  in.drive_heartbeat_missing = heartbeats_.status(drive_.node()).timed_out;
  in.drive_have_status = fb.have_status;
  in.drive_status_age_ns = now_ns - static_cast<std::int64_t>(fb.status_time_ns);
  in.inclinometer_healthy = theta.ok() && !axis_.inclinometer_frozen();
  const co::NodeHeartbeatStatus drive_hb = heartbeats_.status(drive_.node());
  in.drive_pre_operational = drive_hb.seen && drive_hb.state == co::NmtState::kPreOperational;
  in.inclinometer_status = theta.status;
  in.inclinometer_frozen = axis_.inclinometer_frozen();
  in.inclinometer_heartbeat_missing = heartbeats_.status(config_.inclinometer.node).timed_out;
  in.cart_beyond_speed_limit = fb.have_status && speed_guard_.too_fast_to_reset(fb.velocity_mps);
  const SupervisorState state = supervisor_.state();
  if (state != SupervisorState::kFault && state != SupervisorState::kStopped &&
      monitor_.inclinometer_failed()) {
    // Nothing to re-enable: only the inclinometer's latch, and only at rest in ready.
    const FaultResetAnswer a =
        monitor_.answer_inclinometer_reset(state == SupervisorState::kReady, in);
    push(EventKind::kFaultReset, now_ns, a.text);
    if (a.inclinometer_cleared) axis_.restart_after_fault_reset(true, "");
    return;
  }
  const char* refused = monitor_.fault_reset_refusal(in);
  if (!refused && hoist_) refused = hoist_->reset_refusal(now_ns);
  if (!refused) supervisor_.operator_fault_reset(now_ns, refused);  // false: it says why
  const FaultResetAnswer a = monitor_.answer_fault_reset(refused, in.inclinometer_healthy);
  push(EventKind::kFaultReset, now_ns, a.text);
  if (!a.accepted) {
    apply(a.decision, now_ns);  // a drive back pre-operational is started
    return;
  }
  speed_guard_.rearm();
  if (hoist_ && hoist_->state() == HoistState::kFault) {
    const char* hoist_refused = nullptr;
    hoist_->fault_reset(now_ns, hoist_refused);  // checked above: it enables again
  }
  axis_.restart_after_fault_reset(a.inclinometer_cleared, monitor_.inclinometer_reason());
  apply(a.decision, now_ns);
}

// The periods since the last tick: 1 on time; more when the thread woke late and skipped
// periods (antiswayd's timer skips them), never 0. A tick's period is the one it woke in, counted
// on the timer's grid: the earliest wake-up seen relative to its period count (the least
// latency), so that a wake-up late by less than a period is not taken for a missed period.
int RtCycle::elapsed_periods(std::int64_t now_ns) {
  if (!ticked_) {
    ticked_ = true;
    grid_origin_ns_ = now_ns;
    return 1;
  }
  if (!config_.catch_up_late_ticks) {
    ++tick_;
    return 1;
  }
  const std::int64_t since = now_ns - grid_origin_ns_;
  const std::uint64_t slot = since > 0 ? static_cast<std::uint64_t>(since / period_ns_) : 0;
  const std::uint64_t next = std::max(tick_ + 1, slot);
  const std::uint64_t periods = next - tick_;
  tick_ = next;
  grid_origin_ns_ =
      std::min(grid_origin_ns_, now_ns - static_cast<std::int64_t>(tick_) * period_ns_);
  if (periods == 1) return 1;
  ++counters_.late_ticks;
  const auto caught_up = static_cast<int>(
      std::min<std::uint64_t>(periods, static_cast<std::uint64_t>(config_.max_catch_up_periods)));
  counters_.caught_up_periods += static_cast<std::uint64_t>(caught_up - 1);
  return caught_up;
}

void RtCycle::tick(std::int64_t now_ns) {
  const auto now = static_cast<std::uint64_t>(now_ns);
  const int periods = elapsed_periods(now_ns);
  // 1. Frames, heartbeats, bus, buttons, the operator's requests.
  drivers::CanFrame frame;
  while (bus_.receive(frame)) dispatch(frame, now_ns);
  check_heartbeats(now_ns);
  watch_bus(now_ns);
  buttons_ = read_buttons(now);
  if (stop_requested_.exchange(false, std::memory_order_acquire)) {
    supervisor_.request_stop(now_ns, stop_reason_.load(std::memory_order_relaxed));
  }
  handle_fault_reset(now_ns);

  // 2. State; the inclinometer's health once its watch has seen this tick.
  const drivers::DriveFeedback& fb = drive_.feedback();
  const drivers::InclinometerReading theta = inclinometer_.read(now);
  const AxisEstimate& est =
      axis_.estimate({now_ns, fb, theta, monitor_.inclinometer_failed(), periods});
  if (est.restarted) {
    push(EventKind::kEstimatorReset, now_ns, "state estimate not finite: restarted");
  }
  apply(monitor_.check_inclinometer(theta.status, est.inclinometer_frozen, est.started,
                                    supervisor_.commissioned()),
        now_ns);
  const control::State x = est.state;
  check_speed(now_ns, fb);
  check_drive_feedback(now_ns);
  handle_jog_request(now_ns, fb, x);

  // 3. Supervisor and reference.
  SupervisorTick in;
  in.now_ns = now_ns;
  in.have_drive_status = fb.have_status;
  in.statusword = fb.statusword;
  in.button_pressed = buttons_.forward || buttons_.backward;
  in.cart_velocity_mps = x[control::kCartVel];
  in.theta_rad = x[control::kTheta];
  in.theta_dot_rad_s = x[control::kThetaDot];
  in.plan_expired = axis_.plan_expired() && !axis_.has_fallback();  // else it stops on that
  in.scheme_at_rest = axis_.scheme_at_rest();
  // With a hoist the pendulum is as long as its rope (the last plausible length).
  const bool rope_valid = hoist_ && hoist_->rope().valid;
  const double rope_m = rope_valid ? hoist_->rope().length_m : 0.0;
  const double rope_speed_mps = rope_valid ? hoist_->rope().speed_mps : 0.0;
  if (rope_m > 0.0) in.pendulum_omega_rad_s = std::sqrt(config_.rope.gravity_mps2 / rope_m);
  const SupervisorCommand cmd = supervisor_.step(in);
  tick_hoist(now_ns, periods);
  const double w = cmd.operator_reference
                       ? control::operator_reference(buttons_.forward, buttons_.backward,
                                                     config_.reference_speed_mps)
                       : 0.0;

  // 4. The axis: its snapshot out (the MPC plans from it), the scheme on the newest plan.
  AxisOutput out = axis_.update({now_ns, tick_, w, cmd.run_scheme, buttons_.forward,
                                 buttons_.backward, cmd.state, periods, rope_m, rope_speed_mps});
  log_axis(out, now_ns);
  run_jog(now_ns, cmd, fb, theta, est.theta_new, out);

  // 5. Process data, SYNC, heartbeat.
  transmit(cmd, out, now_ns);
  output_.tick = tick_;
  output_.state = supervisor_.state();
  output_.reference_mps = w;
  output_.force_ff_n = out.force_ff_n;
  output_.plan = out.plan.choice;
  output_.substep = out.plan.substep;
  output_.state_used = x;
  output_.rope_length_m = rope_m > 0.0 ? rope_m : config_.rope.nominal_length_m;
  ++counters_.ticks;
  publish_health();
}

// Whatever the scheme does: the drive's measured speed beyond the limit and its margin is a fault
// (the supervisor quick-stops the drive). Only a fresh answer counts (a silent drive is the
// heartbeat's and the feedback watch's business).
void RtCycle::check_speed(std::int64_t now_ns, const drivers::DriveFeedback& fb) {
  if (!supervisor_.commissioned() || !fb.have_status) return;
  const bool fresh = now_ns - static_cast<std::int64_t>(fb.status_time_ns) < kFreshFeedbackNs;
  if (const char* reason = speed_guard_.check(now_ns, fb.velocity_mps, fresh)) {
    supervisor_.fault(now_ns, reason);
  }
}

// The drive enabled but its feedback gone (its transmitter dead, its PDOs stopped while it still
// obeys RPDO1): the loop would drive on the estimator's prediction alone, whose drift the stiff
// velocity loop turns into force, until the heartbeat consumer notices (a soak saw a silent drive
// take the cart from 1.0 to 1.34 m/s in the 195 ms before the heartbeat timeout). Counted in SYNCs
// as well as in time (SyncPdoAge), so that a stalled loop, which sends no SYNC, is no loss.
void RtCycle::check_drive_feedback(std::int64_t now_ns) {
  const SupervisorState state = supervisor_.state();
  const bool enabled = state == SupervisorState::kReady || state == SupervisorState::kOperating ||
                       state == SupervisorState::kStopping || state == SupervisorState::kJogging;
  if (!supervisor_.commissioned() || !enabled || !drive_feedback_age_.has_value()) return;
  if (!drive_feedback_age_.stale(static_cast<std::uint64_t>(now_ns))) {
    drive_feedback_lost_ = false;
    return;
  }
  if (drive_feedback_lost_) return;
  drive_feedback_lost_ = true;
  supervisor_.fault(now_ns,
                    "drive feedback lost (no TPDO1 for safety.drive_feedback_stale_s and as many "
                    "SYNCs)");
}

// The hoist: enabled once commissioning is done, its buttons drive it while the travel may drive
// (ready, operating: an operator's release stop included), else it holds. A hoist fault brings
// the travel to a controlled stop (its sway-free stop on the last plausible rope), then fault.
void RtCycle::tick_hoist(std::int64_t now_ns, int periods) {
  if (!hoist_) return;
  if (!hoist_started_ && supervisor_.commissioned()) {
    hoist_->start();
    hoist_started_ = true;
  }
  const SupervisorState s = supervisor_.state();
  HoistInputs in;
  in.now_ns = now_ns;
  in.command = buttons_.hoist_up     ? control::HoistCommand::kUp
               : buttons_.hoist_down ? control::HoistCommand::kDown
                                     : control::HoistCommand::kNone;
  in.hold = s != SupervisorState::kReady && s != SupervisorState::kOperating;
  in.periods = periods;
  const HoistState before = hoist_->state();
  hoist_out_ = hoist_->tick(in);
  const HoistRope rope = hoist_->rope();
  const std::uint8_t node = hoist_->drive().node();
  if (hoist_out_.fault_reason) {
    push(EventKind::kHoist, now_ns, hoist_out_.fault_reason, 0, node, rope.length_m,
         rope.speed_mps);
    supervisor_.fault_after_stop(now_ns, hoist_out_.fault_reason);
  }
  if (hoist_out_.limit_changed) {
    const bool at_limit = hoist_out_.limit != control::HoistLimit::kNone;
    push(EventKind::kHoist, now_ns,
         at_limit ? control::to_string(hoist_out_.limit) : "left the soft limit",
         at_limit ? 1u : 2u, node, rope.length_m, rope.speed_mps);
  }
  if (before != HoistState::kEnabled && hoist_out_.state == HoistState::kEnabled) {
    push(EventKind::kHoist, now_ns, "drive enabled: the up/down buttons move the hook", 3, node,
         rope.length_m, rope.speed_mps);
  }
}

// A jog request from the control socket: started when the supervisor is ready and the jog's own
// checks pass, else refused; either way health().jog answers for its id.
void RtCycle::handle_jog_request(std::int64_t now_ns, const drivers::DriveFeedback& fb,
                                 const control::State& x) {
  const std::uint32_t id = jog_requested_id_.load(std::memory_order_acquire);
  if (id == jog_handled_id_) return;
  jog_handled_id_ = id;
  const JogRequest request = jog_request_.read();
  JogMeasurement at;
  at.now_ns = now_ns;
  at.position_m = fb.position_m;
  at.velocity_mps = fb.velocity_mps;
  at.theta_rad = x[control::kTheta];
  at.theta_dot_rad_s = x[control::kThetaDot];
  const char* refused = nullptr;
  if (!fb.have_status || !fb.have_position || !axis_.started()) {
    refused = "no drive feedback yet";
  } else {
    refused = jog_.refusal(request, at);
  }
  if (!refused && (buttons_.forward || buttons_.backward)) refused = "a travel button is pressed";
  if (!refused && supervisor_.begin_jog(now_ns, refused)) {
    jog_.start(request, at);
  } else {
    jog_.refuse(request, refused);
  }
  jog_event(now_ns);
}

// The jog's set-point replaces the scheme's (which the supervisor does not run while jogging).
void RtCycle::run_jog(std::int64_t now_ns, const SupervisorCommand& cmd,
                      const drivers::DriveFeedback& fb, const drivers::InclinometerReading& theta,
                      bool theta_new, AxisOutput& out) {
  if (!jog_.active()) return;
  if (!cmd.jog) {  // a stop, a fault or the drive ended it
    jog_.abort(now_ns, "the supervisor left the jog (stop request, fault or drive)");
    axis_.restart_scheme();
    jog_event(now_ns);
    return;
  }
  if (buttons_.forward || buttons_.backward) {
    jog_.abort(now_ns, "a travel button was pressed");
    supervisor_.end_jog(now_ns, "jog aborted: a travel button was pressed", false);
    axis_.restart_scheme();
    jog_event(now_ns);
    out.force_n = out.force_ff_n = out.velocity_reference_mps = 0.0;
    return;
  }
  JogMeasurement m;
  m.now_ns = now_ns;
  m.position_m = fb.position_m;
  m.velocity_mps = fb.velocity_mps;
  m.theta_rad = theta.angle_rad;
  m.theta_new = theta_new;
  const JogSetpoint sp = jog_.tick(m);
  out.force_n = sp.force_n;
  out.force_ff_n = 0.0;
  out.velocity_reference_mps = sp.velocity_mps;
  if (sp.finished) {
    supervisor_.end_jog(now_ns, jog_.report().reason, !sp.return_to_ready);
    axis_.restart_scheme();
    jog_event(now_ns);
  }
}

void RtCycle::jog_event(std::int64_t now_ns) {
  const JogReport& r = jog_.report();
  push(EventKind::kJog, now_ns, r.reason, r.id, 0, r.speed_mps, r.distance_m);
}

// The axis's news in the order it happened: the plan, the stop it asks for, the fallback taking
// over, the non-finite set-point it replaced.
void RtCycle::log_axis(const AxisOutput& out, std::int64_t now_ns) {
  if (out.plan_rejected) {
    push(EventKind::kPlanRejected, now_ns, control::to_string(out.rejected_status),
         static_cast<std::uint32_t>(out.rejected_status));
  }
  if (out.plan_choice_changed && out.plan.choice == PlanChoice::kShifted) {
    push(EventKind::kPlanShifted, now_ns, "running on the shifted previous plan", 0, 0,
         out.plan.shift_periods);
  } else if (out.plan_choice_changed && out.plan.choice == PlanChoice::kExpired) {
    push(EventKind::kPlanExpired, now_ns, "no usable MPC plan", 0, 0,
         static_cast<double>(out.plan.age_ticks));
  }
  if (out.stop_request) supervisor_.request_stop(now_ns, out.stop_request);
  if (out.fallback_engaged) push(EventKind::kDegraded, now_ns, out.fallback_engaged);
  if (out.nonfinite) {
    push(EventKind::kNonFiniteForce, now_ns, "non-finite set-point replaced before the bus", 0, 0,
         out.nonfinite_force_n, out.nonfinite_velocity_mps);
    supervisor_.force_not_finite(now_ns);
  }
}

void RtCycle::transmit(const SupervisorCommand& cmd, const AxisOutput& out, std::int64_t now_ns) {
  std::uint16_t controlword = cmd.controlword;
  double force = out.force_n, velocity = out.velocity_reference_mps;
  output_.sent_process_data = false;
  if (tx_.pending() > 0) {
    const std::size_t resent = tx_.flush(bus_);
    if (resent > 0) {
      push(EventKind::kSendRetried, now_ns, "in their original order", 0, 0,
           static_cast<double>(resent));
    }
    if (tx_.pending() == 0) tx_full_reported_ = false;
  }
  // The last clamp, for every mode (scheme, fallback, stop, jog).
  bool clamped_velocity = false, clamped_force = false;
  velocity = speed_guard_.clamp_velocity(velocity, clamped_velocity);
  force = speed_guard_.clamp_force(force, clamped_force);
  const bool clamped = clamped_velocity || clamped_force;
  if (clamped) ++counters_.clamped_setpoints;
  if (clamped && !last_clamped_) {
    push(EventKind::kSetpointSaturated, now_ns, "set-point clipped to the configured limits", 0, 0,
         force, velocity);
  }
  last_clamped_ = clamped;
  if (cmd.cyclic) {
    drivers::CanFrame rpdo;
    drivers::CommandStatus status = drive_.encode_rpdo1(controlword, force, velocity, rpdo);
    if (status == drivers::CommandStatus::kNotANumber) {  // unreachable after the axis's guard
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
    if (hoist_ && hoist_out_.cyclic) {
      send(hoist_out_.rpdo1, now_ns);
      ++counters_.rpdo_sent;
    }
    send(sync_.next_frame(), now_ns);
    if (hoist_) hoist_->sync_sent();
    axis_.sync_sent(now_ns);
    drive_feedback_age_.sync_sent();
    inclinometer_.sync_sent();
    inputs_.sync_sent();
    ++counters_.syncs_sent;
    output_.sent_process_data = true;
  }
  if (config_.master_heartbeat_period_ns > 0) {
    if (auto hb = master_heartbeat_.poll(static_cast<std::uint64_t>(now_ns),
                                         co::NmtState::kOperational)) {
      send(*hb, now_ns);
      ++counters_.heartbeats_sent;
    }
  }
  output_.controlword = controlword;
  output_.force_n = force;
  output_.velocity_reference_mps = velocity;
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

void RtCycle::publish_health() {
  static_cast<AxisCounters&>(counters_) = axis_.counters();
  static_cast<FaultStatus&>(h_) = monitor_.status();
  h_.degraded = axis_.degraded();
  h_.degraded_reason = axis_.degraded_reason();
  h_.rope_estimated_m = axis_.rope_estimated_m();
  h_.rope_filter_m = axis_.rope_filter_m();
  const drivers::TxRetryCounters tc = tx_.counters();
  h_.tx_queued = tc.queued;
  h_.tx_retried = tc.retried_ok;
  h_.tx_dropped = tc.dropped;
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
  h_.jog = jog_.report();
  if (hoist_) {
    const HoistRope rope = hoist_->rope();
    h_.hoist.present = true;
    h_.hoist.state = hoist_->state();
    h_.hoist.rope_valid = rope.valid;
    h_.hoist.rope_length_m = rope.length_m;
    h_.hoist.rope_speed_mps = rope.speed_mps;
    h_.hoist.reference_mps = hoist_out_.reference_mps;
    h_.hoist.limit = hoist_out_.limit;
    h_.hoist.last_fault = hoist_->last_fault();
    h_.hoist.heartbeat = heartbeat_of(hoist_->drive().node());
  }
  health_.write(h_);
}

}  // namespace antisway::core
