#include "daemon/core/axis_controller.hpp"

#include <algorithm>
#include <cmath>

namespace antisway::core {

namespace {
// Exponential average over about 200 ticks (0.2 s at 1 kHz).
constexpr double kForceAverageWeight = 1.0 / 200.0;
// What a scheme without MPC, and the open-loop fallback, are ticked with.
const control::MpcPlan kNoPlan{};
}  // namespace

AxisController::AxisController(const AxisControllerConfig& config,
                               control::ControllerScheme& scheme,
                               control::StateEstimator& estimator, SnapshotSink& snapshots,
                               PlanSource& plans)
    : config_(config),
      scheme_(scheme),
      estimator_(&estimator),
      snapshots_(snapshots),
      plans_(plans),
      plan_selector_(config.plan),
      inclinometer_watch_(config.inclinometer_watch),
      rope_(config.rope),
      sync_answers_(config.feedback_forgive_ticks),
      slope_age_(estimator.max_theta_age_steps()),
      rope_filter_m_(config.rope.nominal_length_m) {}

void AxisController::set_fallback(control::FallbackScheme* fallback) {
  fallback_ = fallback;
  if (fallback_) fallback_->reset(control::State::Zero());
}

void AxisController::take_retuned_estimator() {
  if (handover_ == nullptr) return;
  double rope_m = 0.0;
  control::StateEstimator* fresh = handover_->take(estimator_, rope_m);
  if (fresh == nullptr) return;
  // take() made it adopt the estimate (same configuration but the rope: the same augmented
  // state, so that cannot throw) before it gave the old filter back.
  estimator_ = fresh;
  ++counters_.estimator_retunes;
  rope_filter_m_ = rope_m;
  // With a hoist the fallback's shaper follows the measured rope every tick instead (update()).
  if (fallback_ != nullptr && !degraded_ && rope_measured_m_ <= 0.0) fallback_->retune_rope(rope_m);
}

const AxisEstimate& AxisController::estimate(const AxisMeasurements& in) {
  const drivers::DriveFeedback& fb = in.drive;
  const drivers::InclinometerReading& theta = in.theta;
  measured_ = in;
  estimate_.restarted = false;
  const bool sample = slope_fresh_ && theta.ok();
  slope_fresh_ = false;
  inclinometer_watch_.update(in.now_ns, sample, theta.angle_rad, fb.velocity_mps);
  estimate_.inclinometer_frozen = inclinometer_watch_.frozen();
  // A failed inclinometer is not believed again before the operator's fault reset.
  const bool theta_usable = theta.ok() && !in.inclinometer_failed && !inclinometer_watch_.frozen();
  const bool theta_new = sample && theta_usable;
  estimate_.theta_new = theta_new;
  // The measured angle, not the estimate: the filter's prediction assumes the configured rope.
  // Its filters count samples as periods: a late tick's sample is held over the periods it
  // stands for.
  if (theta_new) {
    for (int k = 0; k < std::max(1, in.elapsed_periods); ++k) {
      rope_.update(fb.velocity_mps, theta.angle_rad);
    }
  }
  // Whether the newest TPDO1 and TPDO2 answer the last SYNC, once per tick.
  const bool drive_current = sync_answers_.current();
  counters_.feedback_recounts = sync_answers_.forgiven();
  take_retuned_estimator();
  if (!estimate_.started) {
    if (!fb.have_status || !fb.have_position || !theta.ok()) {
      estimate_.state = control::State::Zero();
      return estimate_;
    }
    estimator_->reset(control::State(fb.position_m, fb.velocity_mps, theta.angle_rad, 0.0));
    estimate_.started = true;
  } else {
    // The torque actual of the last TPDO2 is the force the drive applied over the period that
    // just ended (also when it limited, ramped or coasted); without it, the force the loop
    // commanded for that period.
    const double held_force_n = drive_current ? fb.force_n : last_force_n_;
    estimator_->predict(held_force_n);
    // A tick without both of the drive's TPDOs of the last SYNC predicts only: none new (late
    // or lost on the bus), or only an earlier SYNC's. An answer a period old taken for the
    // present is worse than none: its position is v T behind, which the filter (position noise
    // of micrometres) reads as a real error and turns into a jump of the velocity estimate. In
    // the loaded test VM, where the simulated drive's answers sometimes straddle two ticks, that
    // jump made the PID command full force back and forth at a steady 1 m/s.
    if (drive_current) {
      // The slope's age by the SYNC it answers (SlopeAge, from its receive stamp): 0 when it
      // came after the last SYNC like the drive's pair; each SYNC sent after it one period more
      // behind the present than the sensor's own delay. One older than the filter's history is
      // not used: an angle at a lag the filter does not hold is no measurement.
      const int age = theta_new ? slope_age_.age(theta.time_ns) : 0;
      const int max_age = slope_age_.max_age();
      const bool use_theta = theta_new && age <= max_age;
      counters_.aged_slopes += use_theta && age > 0;
      counters_.too_old_slopes += theta_new && !use_theta;
      counters_.max_slope_age_periods =
          std::max<std::uint64_t>(counters_.max_slope_age_periods, static_cast<std::uint64_t>(age));
      estimator_->correct(fb.position_m, fb.velocity_mps, theta.angle_rad, use_theta,
                          std::min(age, max_age));
    } else {
      ++counters_.stale_feedback_ticks;
      counters_.old_feedback_ticks += sync_answers_.answered();
    }
    // A late tick: the answers describe the last SYNC, the periods since then passed with the
    // drive holding that force (CST; in CSV its own loop's, the torque actual the best guess).
    // Predicting on through them keeps the estimate in the present, where the scheme acts.
    for (int k = 1; k < in.elapsed_periods; ++k) estimator_->predict(held_force_n);
  }
  control::State x = estimator_->state();
  if (!x.allFinite()) {
    ++counters_.estimator_resets;
    estimate_.restarted = true;
    x = control::State(fb.position_m, fb.velocity_mps, theta.ok() ? theta.angle_rad : 0.0, 0.0);
    estimator_->reset(x);
  }
  if (config_.state_source == StateSource::kMeasured) {
    x[control::kCartPos] = fb.position_m;
    x[control::kCartVel] = fb.velocity_mps;
    if (theta_usable) x[control::kTheta] = theta.angle_rad;
  }
  estimate_.state = x;
  return estimate_;
}

void AxisController::publish_snapshot(const AxisDemand& in) {
  StateSnapshot snap;
  snap.tick = in.tick;
  snap.time_ns = in.now_ns;
  snap.estimate_valid = estimate_.started;
  for (int i = 0; i < 4; ++i) snap.state[static_cast<std::size_t>(i)] = estimate_.state[i];
  snap.reference_mps = in.reference_mps;
  snap.force_n = last_force_n_;
  snap.force_disturbance_n = force_disturbance_n();
  snap.rope_length_m = rope_length_m();
  snap.rope_speed_mps = rope_speed_mps_;
  snap.measured_position_m = measured_.drive.position_m;
  snap.measured_velocity_mps = measured_.drive.velocity_mps;
  snap.measured_theta_rad = measured_.theta.angle_rad;
  snap.theta_ok = measured_.theta.ok();
  snap.forward = in.forward;
  snap.backward = in.backward;
  snap.statusword = measured_.drive.statusword;
  snap.supervisor = in.supervisor;
  snapshots_.publish(snap);
}

AxisOutput AxisController::update(const AxisDemand& in) {
  if (in.rope_length_m > 0.0 && std::isfinite(in.rope_length_m)) {
    rope_measured_m_ = in.rope_length_m;
    rope_speed_mps_ = std::isfinite(in.rope_speed_mps) ? in.rope_speed_mps : 0.0;
  }
  // The scheme's 1 kHz side and the fallback's shaper on the hoisted rope of the moment (the MPC
  // side gets it with the snapshot); only when it moved: a rope at rest changes nothing.
  if (rope_measured_m_ > 0.0 && rope_measured_m_ != rope_followed_m_) {
    scheme_.observe_rope_length_for_tick(rope_measured_m_);
    if (fallback_ != nullptr) fallback_->follow_rope(rope_measured_m_);
    plan_selector_.follow_rope(rope_measured_m_);
    rope_followed_m_ = rope_measured_m_;
  }
  // The snapshot first: an inline MPC answers it with this tick's plan.
  publish_snapshot(in);
  AxisOutput o;
  const control::State& x = estimate_.state;
  SelectedPlan& selected = o.plan;
  if (scheme_.uses_mpc()) {
    if (plans_.take(plan_in_)) {
      if (plan_selector_.offer(plan_in_)) {
        ++counters_.plans_taken;
        counters_.late_plans_taken += in.tick > plan_in_.first_tick + 1;
      } else {
        o.plan_rejected = true;
        o.rejected_status = plan_in_.status;
      }
    }
    selected = plan_selector_.select(in.tick, x);
    o.plan_choice_changed = selected.choice != last_plan_choice_;
    last_plan_choice_ = selected.choice;
    counters_.shifted_plan_ticks += selected.choice == PlanChoice::kShifted;
    counters_.expired_plan_ticks += selected.choice == PlanChoice::kExpired;
    last_plan_expired_ = selected.choice == PlanChoice::kExpired;
    if (last_plan_expired_ && fallback_ && !degraded_ && in.run_scheme && estimate_.started) {
      fallback_pending_ = "no usable MPC plan";
      o.stop_request = "no usable MPC plan: controlled stop on the open-loop fallback";
    }
  } else {
    selected.plan = &kNoPlan;
  }

  const control::TickOutput out = run_scheme(in, o);

  // Nothing non-finite goes to the drive.
  const bool csv = config_.drive_mode == drivers::cia402::Mode::kCyclicSynchronousVelocity;
  double force = csv ? out.force_ff_n : out.force_n;
  double velocity = csv ? out.cart_velocity_reference_mps : 0.0;
  if (!in.run_scheme || !estimate_.started) velocity = 0.0;
  if (!std::isfinite(force) || !std::isfinite(velocity)) {
    ++counters_.nonfinite_caught;
    o.nonfinite = true;
    o.nonfinite_force_n = force;
    o.nonfinite_velocity_mps = velocity;
    force = 0.0;
    velocity = measured_.drive.velocity_mps;  // CSV: no velocity step; the stop brings it down
  }
  o.force_n = force;
  o.velocity_reference_mps = velocity;
  o.force_ff_n = std::isfinite(out.force_ff_n) ? out.force_ff_n : 0.0;
  last_force_n_ = force;
  if (in.run_scheme) {
    force_average_n_ += (force - force_average_n_) * kForceAverageWeight;
  } else {
    force_average_n_ = 0.0;
  }
  return o;
}

control::TickOutput AxisController::run_scheme(const AxisDemand& in, AxisOutput& o) {
  control::TickOutput out{0.0, 0.0, 0.0};
  if (!in.run_scheme || !estimate_.started) return out;
  const control::State& x = estimate_.state;
  if (fallback_pending_ && !degraded_) {
    // From where the cart is (the old scheme's reference may already be far ahead of it, e.g.
    // an MPC braking hard), with the force that held it lately (its 0.2 s average): taking over
    // the last force of such a transient would go on braking at that rate.
    const bool was_driving = !restart_scheme_;
    fallback_->engage(x, x[control::kCartVel], was_driving ? force_average_n_ : 0.0);
    degraded_ = true;
    degraded_reason_ = fallback_pending_;
    o.fallback_engaged = fallback_pending_;
    restart_scheme_ = false;
  }
  fallback_pending_ = nullptr;
  if (restart_scheme_) {
    scheme_.reset_loop(x);  // after a fault reset: at rest, from the measured state
    restart_scheme_ = false;
  }
  // A late tick runs the periods it missed first (their set-points never reach the drive), each
  // on the plan and sub-step of its own period, then this one's.
  const int periods = std::max(1, in.elapsed_periods);
  if (degraded_) {
    for (int k = periods - 1; k >= 0; --k) out = fallback_->tick(x, in.reference_mps, kNoPlan, 0);
    ++counters_.degraded_ticks;
  } else {
    scheme_.observe_disturbance_for_tick(estimator_->force_disturbance_n());
    for (int k = periods - 1; k > 0; --k) {
      const std::uint64_t missed_tick = in.tick - static_cast<std::uint64_t>(k);
      const SelectedPlan missed =
          scheme_.uses_mpc() ? plan_selector_.select(missed_tick, x) : SelectedPlan{&kNoPlan, 0};
      scheme_.tick(x, in.reference_mps, *missed.plan, missed.substep);
    }
    // The missed periods' selections may have rebuilt the shifted plan this tick's points to.
    if (periods > 1 && scheme_.uses_mpc()) o.plan = plan_selector_.select(in.tick, x);
    out = scheme_.tick(x, in.reference_mps, *o.plan.plan, o.plan.substep);
    scheme_ran_ = true;
  }
  return out;
}

void AxisController::restart_after_fault_reset(bool inclinometer_cleared,
                                               const char* inclinometer_reason) {
  if (inclinometer_cleared) {
    degraded_ = false;
    degraded_reason_ = "";
    inclinometer_watch_.reset();
  } else if (degraded_) {
    degraded_ = false;  // engaged again, at rest, on the first tick that runs a scheme
    fallback_pending_ = inclinometer_reason;
  }
  restart_scheme_ = true;
}

std::optional<bool> AxisController::scheme_at_rest() const {
  // The open-loop fallback has none: the supervisor's own rule then.
  if (degraded_ || !scheme_ran_) return std::nullopt;
  return scheme_.at_rest();
}

double AxisController::force_disturbance_n() const {
  return estimate_.started ? estimator_->force_disturbance_n() : 0.0;
}

}  // namespace antisway::core
