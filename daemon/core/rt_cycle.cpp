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

RtCycle::RtCycle(const RtCycleConfig& config, drivers::CanBus& bus,
                 control::ControllerScheme& scheme, control::StateEstimator& estimator,
                 Supervisor& supervisor, SnapshotSink& snapshots, PlanSource& plans,
                 EventSink& events, drivers::OperatorInputs* external_buttons)
    : config_(config),
      bus_(bus),
      scheme_(scheme),
      estimator_(estimator),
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
      plan_selector_(config.plan) {
  for (const HeartbeatWatchEntry& w : config.heartbeat_watches) {
    heartbeats_.watch(w.node, w.timeout_ns);
  }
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
  const bool lost = e.kind == co::HeartbeatEventKind::kTimeout;
  const bool rebooted = e.kind == co::HeartbeatEventKind::kBootUp;
  const bool left_operational = e.kind == co::HeartbeatEventKind::kStateChanged && e.state &&
                                *e.state != co::NmtState::kOperational;
  if (!lost && !rebooted && !left_operational) return;
  if (is_drive) {
    supervisor_.fault(now_ns, lost       ? "drive heartbeat lost"
                              : rebooted ? "drive rebooted (boot-up message)"
                                         : "drive left NMT operational");
  } else {
    supervisor_.request_stop(now_ns, lost       ? "heartbeat of a sensor node lost"
                                     : rebooted ? "a sensor node rebooted"
                                                : "a sensor node left NMT operational");
  }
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
    if (r.emcy.is_error_reset() || !supervisor_.commissioned()) return;
    if (r.emcy.node == drive_.node()) {
      supervisor_.fault(now_ns, "EMCY from the drive");
    } else {
      supervisor_.request_stop(now_ns, "EMCY from a sensor node");
    }
    return;
  }
  switch (drive_.on_frame(frame, now)) {
    case drivers::DriveFrameStatus::kTpdo1:
    case drivers::DriveFrameStatus::kTpdo2:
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

control::State RtCycle::estimate(std::int64_t now_ns) {
  const drivers::DriveFeedback& fb = drive_.feedback();
  const drivers::InclinometerReading theta = inclinometer_.read(static_cast<std::uint64_t>(now_ns));
  const bool theta_new = theta_fresh_ && theta.ok();
  theta_fresh_ = false;
  if (!estimate_started_) {
    if (!fb.have_status || !fb.have_position || !theta.ok()) return control::State::Zero();
    estimator_.reset(control::State(fb.position_m, fb.velocity_mps, theta.angle_rad, 0.0));
    estimate_started_ = true;
  } else {
    // The torque actual of the last TPDO2 is the force the drive applied over the period that
    // just ended (also when it limited, ramped or coasted).
    estimator_.predict(fb.force_n);
    estimator_.correct(fb.position_m, fb.velocity_mps, theta.angle_rad, theta_new);
  }
  control::State x = estimator_.state();
  if (!x.allFinite()) {
    ++counters_.estimator_resets;
    push(EventKind::kEstimatorReset, now_ns, "state estimate not finite: restarted");
    x = control::State(fb.position_m, fb.velocity_mps, theta.ok() ? theta.angle_rad : 0.0, 0.0);
    estimator_.reset(x);
  }
  if (config_.state_source == StateSource::kMeasured) {
    x[control::kCartPos] = fb.position_m;
    x[control::kCartVel] = fb.velocity_mps;
    if (theta.ok()) x[control::kTheta] = theta.angle_rad;
  }
  return x;
}

void RtCycle::send(const drivers::CanFrame& frame, std::int64_t now_ns) {
  const drivers::SendResult r = bus_.send(frame);
  if (r == drivers::SendResult::kSent) return;
  ++counters_.send_failures;
  push(EventKind::kSendFailed, now_ns, "CAN send failed", frame.id, 0, static_cast<double>(r));
}

void RtCycle::tick(std::int64_t now_ns) {
  const auto now = static_cast<std::uint64_t>(now_ns);
  // 1. Frames, heartbeats, buttons.
  drivers::CanFrame frame;
  while (bus_.receive(frame)) dispatch(frame, now_ns);
  check_heartbeats(now_ns);
  buttons_ = external_buttons_ ? external_buttons_->update(now) : inputs_.update(now);
  if (stop_requested_.exchange(false, std::memory_order_relaxed)) {
    supervisor_.request_stop(now_ns, "stop requested (signal)");
  }

  // 2. State.
  const control::State x = estimate(now_ns);
  const drivers::DriveFeedback& fb = drive_.feedback();
  const drivers::InclinometerReading theta = inclinometer_.read(now);
  if (estimate_started_ && !theta.ok() &&
      (supervisor_.state() == SupervisorState::kReady ||
       supervisor_.state() == SupervisorState::kOperating)) {
    supervisor_.request_stop(now_ns, theta.status == drivers::InclinometerStatus::kStale
                                         ? "inclinometer stale"
                                         : "inclinometer out of range");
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
  in.plan_expired = last_plan_expired_;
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
  snap.force_disturbance_n = estimate_started_ ? estimator_.force_disturbance_n() : 0.0;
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
    if (plans_.take(message) && !plan_selector_.offer(message)) {
      push(EventKind::kPlanRejected, now_ns, control::to_string(message.status),
           static_cast<std::uint32_t>(message.status));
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
  } else {
    static const control::MpcPlan kNoPlan{};
    selected.plan = &kNoPlan;
  }

  // 5. Controller.
  control::TickOutput out{0.0, 0.0, 0.0};
  if (cmd.run_scheme && estimate_started_) {
    out = scheme_.tick(x, w, *selected.plan, selected.substep);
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
  ++tick_;
  ++counters_.ticks;
}

}  // namespace antisway::core
