#include "control/antisway_scheme.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "control/pendulum_mode.hpp"
#include "control/plan_mpc.hpp"
#include "control/swing_free_stop.hpp"
#include "control/theta_bias.hpp"

namespace antisway::control {

double disturbance_feedforward_n(double force_disturbance_n, double force_limit_n,
                                 double share_max) {
  if (!std::isfinite(force_disturbance_n)) return 0.0;
  const double cap = std::max(0.0, share_max * force_limit_n);
  return std::clamp(-force_disturbance_n, -cap, cap);
}

StopWeights stop_weights(const CraneParams& model, double swing_weight) {
  const double l = model.rope_length_m;
  const double wn = pendulum_mode(model).natural_frequency_rad_s;
  return StopWeights{swing_weight * l * l, swing_weight * (l * wn) * (l * wn)};
}

PidConfig antisway_pid(const SchemeConfig& c) {
  PidConfig p = c.pid;
  if (c.antisway.pid_kp > 0.0) {
    p.kp = c.antisway.pid_kp;
    p.ti_s = c.antisway.pid_ti_s;
    p.td_s = 0.0;  // a PI loop, as the auto rule's other loops
  }
  return p;
}

double disturbance_filter_time_s(const SchemeConfig& c) {
  if (c.antisway.disturbance_filter_s > 0.0) return c.antisway.disturbance_filter_s;
  // The velocity loop's bandwidth: kp = M wc (auto tuning), so wc = kp / M.
  const double total_mass_kg = c.mpc.model.cart_mass_kg + c.mpc.model.payload_mass_kg;
  return total_mass_kg / antisway_pid(c).kp;
}

namespace {

// First-order low-pass y += a (u - y) with a = T / (tau + T) (backward Euler, stable for any tau).
double disturbance_filter_gain(const SchemeConfig& c) {
  const double tau_s = disturbance_filter_time_s(c);
  return c.pid.period_s / (tau_s + c.pid.period_s);
}

MpcConfig stopping_config(const SchemeConfig& c) {
  MpcConfig m = c.mpc;
  const StopWeights w = stop_weights(c.mpc.model, c.antisway.stop_swing_weight);
  // Never weaker than the driving plan's own sway weights.
  m.weight_sway_rate = std::max(m.weight_sway_rate, w.sway_rate);
  m.weight_sway_angle = std::max(m.weight_sway_angle, w.sway_angle);
  m.terminal_step = std::clamp(
      static_cast<int>(std::lround(c.antisway.stop_terminal_share * m.prediction_horizon)), 1,
      m.prediction_horizon);
  m.terminal_weight = c.antisway.stop_terminal_weight * m.prediction_horizon;
  return m;
}

double pendulum_period_s(const CraneParams& model) {
  return 2.0 * std::numbers::pi / pendulum_mode(model).natural_frequency_rad_s;
}

double pendulum_period_s(const SchemeConfig& c) { return pendulum_period_s(c.mpc.model); }

// With a hoist (SchemeConfig::longest_rope_m > 0) every plan rebuilds itself for the rope of its
// period (HoistingMpc); without one the plans are condensed for the model's rope.
PlanRope plan_rope(const SchemeConfig& c) {
  return c.longest_rope_m > 0.0 ? PlanRope::kHoisted : PlanRope::kFixed;
}

// The model on the longest rope the plans will see: a stop may start there.
CraneParams longest_rope_model(const SchemeConfig& c) {
  CraneParams m = c.mpc.model;
  m.rope_length_m = std::max(m.rope_length_m, c.longest_rope_m);
  return m;
}

// A time as a whole number of MPC periods, at least one (an exact multiple stays as it is).
int mpc_periods(const SchemeConfig& c, double seconds) {
  return std::max(1, static_cast<int>(std::ceil(seconds / c.mpc.period_s - 1e-9)));
}

// The timed stop's plans: one per terminal step up to the fixed stop_time_periods, or up to the
// prediction horizon (a longer stop keeps its terminal at the horizon's end meanwhile).
int timed_stop_steps_max(const SchemeConfig& c) {
  if (!c.antisway.timed_stop) return 0;
  if (c.antisway.stop_time_periods <= 0.0) return c.mpc.prediction_horizon;
  return std::min(
      c.mpc.prediction_horizon,
      mpc_periods(c, c.antisway.stop_time_periods * pendulum_period_s(longest_rope_model(c))));
}

// The stopping plan with its terminal penalty at step k (the release-triggered stop).
std::unique_ptr<PlanMpc> timed_stop_plan(const SchemeConfig& c, int k) {
  MpcConfig m = stopping_config(c);
  m.terminal_step = k;
  m.terminal_weight = c.antisway.timed_stop_weight * m.prediction_horizon;
  return std::make_unique<PlanMpc>(m, plan_rope(c));
}

// One stopping plan per terminal step 1..K, K = timed_stop_steps_max (none if 0).
std::vector<std::unique_ptr<PlanMpc>> timed_stop_plans(const SchemeConfig& c) {
  std::vector<std::unique_ptr<PlanMpc>> plans;
  for (int k = 1; k <= timed_stop_steps_max(c); ++k) plans.push_back(timed_stop_plan(c, k));
  return plans;
}

// The swing about its own mean under which the load counts as hanging quietly: the at-rest rule's
// release threshold (a swing the hold tolerates).
double quiet_swing_m(const SchemeConfig& c) {
  return c.antisway.at_rest.swing_m * c.antisway.at_rest.release_swing_factor;
}

// The plans' force penalty on the deviation from the force that holds the reference speed (the
// model's viscous friction times w; OcpSettings::force_reference_ns_per_m): offset-free at w.
SchemeConfig offset_free(SchemeConfig c) {
  c.mpc.force_reference_ns_per_m = c.mpc.model.cart_viscous_friction_ns_per_m;
  return c;
}

class AntiswayScheme final : public ControllerScheme {
 public:
  explicit AntiswayScheme(const SchemeConfig& c)
      : config_(offset_free(c)),
        drive_mpc_(std::make_unique<PlanMpc>(config_.mpc, plan_rope(config_))),
        stop_mpc_(std::make_unique<PlanMpc>(stopping_config(config_), plan_rope(config_))),
        timed_stop_(timed_stop_plans(config_)),
        timed_stop_rope_m_(timed_stop_.size(), c.mpc.model.rope_length_m),
        plan_config_(config_),
        pid_(antisway_pid(c)),
        at_rest_(c.antisway.at_rest, c.pid.period_s),
        tick_rope_m_(c.mpc.model.rope_length_m),
        natural_frequency_rad_s_(pendulum_mode(c.mpc.model).natural_frequency_rad_s),
        force_limit_n_(std::min(c.mpc.limits.force_max_n, -c.mpc.limits.force_min_n)),
        disturbance_filter_(disturbance_filter_gain(c)),
        bias_plan_(c.mpc.model, c.mpc.period_s, pendulum_period_s(c), c.antisway.theta_bias_max_rad,
                   quiet_swing_m(c)),
        bias_tick_(c.mpc.model, c.pid.period_s, pendulum_period_s(c), c.antisway.theta_bias_max_rad,
                   quiet_swing_m(c)) {
    if (!(c.antisway.disturbance_share_max >= 0.0 && c.antisway.disturbance_share_max <= 1.0) ||
        !(c.antisway.stop_swing_weight >= 0.0) || !(c.antisway.stop_terminal_share > 0.0) ||
        !(c.antisway.stop_terminal_share <= 1.0) || !(c.antisway.stop_terminal_weight >= 0.0) ||
        !(c.antisway.stop_time_periods >= 0.0) ||
        !(c.antisway.stop_force_share > 0.0 && c.antisway.stop_force_share <= 1.0) ||
        !(c.antisway.timed_stop_weight >= 0.0) || !(c.antisway.rope_update_share > 0.0)) {
      throw std::invalid_argument(
          "antisway: disturbance_share_max must be in [0, 1], stop_terminal_share in (0, 1], the "
          "weights and stop_time_periods >= 0, rope_update_share > 0");
    }
  }
  SchemeKind kind() const override { return SchemeKind::kAntisway; }
  bool uses_mpc() const override { return true; }

  // The plan is for the compensated crane; the cancelled force only shortens the drive's share
  // left for the stop (planned_stop_time_s).
  void observe_disturbance_for_plan(double force_disturbance_n) override {
    if (std::isfinite(force_disturbance_n)) plan_disturbance_n_ = force_disturbance_n;
  }
  void observe_rope_length_for_plan(double length_m) override {
    if (std::isfinite(length_m) && length_m > 0.0) observed_rope_m_ = length_m;
  }
  void observe_rope_speed_for_plan(double speed_mps) override {
    if (std::isfinite(speed_mps)) observed_rope_speed_mps_ = speed_mps;
  }
  // The at-rest rule's swing in metres is the load's on the rope of the moment.
  void observe_rope_length_for_tick(double length_m) override {
    if (!std::isfinite(length_m) || length_m <= 0.0) return;
    CraneParams now = config_.mpc.model;
    now.rope_length_m = length_m;
    tick_rope_m_ = length_m;
    natural_frequency_rad_s_ = pendulum_mode(now).natural_frequency_rad_s;
  }
  void observe_disturbance_for_tick(double force_disturbance_n) override {
    // The estimator believes the load pulls the cart with mp g theta; a bias b in theta makes it
    // balance a pull of mp g b that is not there with d. The plan and the loop see theta - b, so
    // the unmodelled force for them is d + mp g b.
    if (config_.antisway.estimate_theta_bias) {
      force_disturbance_n += config_.mpc.model.payload_mass_kg * config_.mpc.model.gravity_mps2 *
                             bias_tick_.bias_rad();
    }
    if (std::isfinite(force_disturbance_n)) {
      tick_disturbance_n_ += disturbance_filter_ * (force_disturbance_n - tick_disturbance_n_);
    }
  }

  // The driving plan while a button is held, the stopping plan (swing weighed) once released;
  // the stopping plan starts cold so that it does not inherit the driving plan's warm start.
  SolveStatus plan(const State& x_measured, double w, MpcPlan& out) override {
    adapt_to_rope();
    const State x = without_bias(x_measured, bias_plan_);
    const RopeMotion rope = plan_rope_motion();
    if (w != 0.0) {
      stopping_ = false;
      return drive_mpc_->step(x, w, rope, out);
    }
    if (!stopping_) {
      stop_mpc_->reset();
      plans_since_release_ = 0;
      stop_steps_ = stop_steps(x);
    }
    stopping_ = true;
    // Release-triggered stop: the plan whose terminal step falls at the stop time after the
    // release (shrinking horizon), then the stopping plan with its terminal at N_P.
    const int remaining = stop_steps_ - plans_since_release_;
    ++plans_since_release_;
    // A stop longer than the horizon keeps its terminal at the horizon's end until its own end
    // comes within it. Each plan warm-starts from the one that solved the previous period.
    if (remaining >= 1) {
      const int steps = static_cast<int>(timed_stop_.size());
      const int k = std::min(remaining, steps);
      PlanMpc& m = timed_plan(k);
      if (remaining == stop_steps_) {
        m.reset();
      } else if (k < steps) {
        if (const PlanMpc* previous = current_timed_plan(k + 1)) {
          m.adopt_warm_start(*previous);
        } else {
          m.reset();
        }
      }
      return m.step(x, 0.0, rope, out);
    }
    if (remaining == 0 && stop_steps_ > 0) {
      if (const PlanMpc* previous = current_timed_plan(1)) stop_mpc_->adopt_warm_start(*previous);
    }
    return stop_mpc_->step(x, 0.0, rope, out);
  }

  TickOutput tick(const State& x_measured, double w, const MpcPlan& plan, int substep) override {
    const bool was_holding = holding_;
    State x = without_bias(x_measured, bias_tick_);
    // While the scheme holds, the bias taken out of theta is the one of the hold's start: the
    // load at rest is the reference. The estimate moves on (its window still holds the braking,
    // where a model error, e.g. a rope shorter than configured, makes it wrong by tenths of a
    // degree) but must not end a hold by itself; it is taken up when the hold ends.
    if (was_holding && config_.antisway.estimate_theta_bias) {
      x[kTheta] = x_measured[kTheta] - held_bias_rad_;
      x[kThetaDot] = x_measured[kThetaDot] - held_rate_bias_rad_s_;
    }
    const double swing_m =
        swing_amplitude_m(tick_rope_m_, natural_frequency_rad_s_, x[kTheta], x[kThetaDot]);
    // After a start, until the operator's first press, the cart stays where it is while the
    // inclinometer's bias is unknown (one pendulum period): a constant reading cannot be told from
    // a swing before that, and the drive must not move on its own to "damp" it.
    if (w != 0.0) pressed_since_reset_ = true;
    const bool start_hold =
        config_.antisway.estimate_theta_bias && !pressed_since_reset_ && !bias_tick_.ready();
    const bool holding = at_rest_.update(w != 0.0, x[kCartVel], swing_m) || start_hold;
    holding_ = holding;
    if (holding && !was_holding) {
      held_bias_rad_ = bias_tick_.bias_rad();
      held_rate_bias_rad_s_ = bias_tick_.rate_bias_rad_s();
    }
    if (!holding) {
      disturbance_ff_n_ = config_.antisway.compensate_disturbance
                              ? disturbance_feedforward_n(tick_disturbance_n_, force_limit_n_,
                                                          config_.antisway.disturbance_share_max)
                              : 0.0;
    }
    if (holding) {
      // At rest: the velocity loop holds v = 0 with the last cancelled force frozen. At standstill
      // the friction is indeterminate and d follows whatever the drive applies, so tracking it
      // would let the force (and the cart) creep.
      if (!was_holding) {
        pid_.reset(0.0, x[kCartVel], disturbance_ff_n_ - pid_.config().kp * x[kCartVel],
                   disturbance_ff_n_);
      }
      disturbance_ff_n_ -= disturbance_filter_ * disturbance_ff_n_;
      last_force_n_ = pid_.update(0.0, x[kCartVel], disturbance_ff_n_);
      return {last_force_n_, disturbance_ff_n_, 0.0};
    }
    double v_ref = plan.cart_velocity_next_mps;
    if (config_.velocity_reference == VelocityReference::kPerSubstep && plan.substeps > 0) {
      v_ref = plan.substep_cart_velocity_mps[std::clamp(substep, 0, plan.substeps - 1)];
    }
    const double ff = plan.force_n + friction_feedforward(config_, v_ref) + disturbance_ff_n_;
    last_force_n_ = pid_.update(v_ref, x[kCartVel], ff);
    return {last_force_n_, ff, v_ref};
  }

  // One stale timed-stop plan (a rope update made it so) condensed again per call, the shortest
  // terminal first: a stop that starts before all are done condenses what it needs in plan().
  void after_plan() override {
    for (std::size_t i = 0; i < timed_stop_.size(); ++i) {
      if (timed_stop_rope_m_[i] != plan_rope_m()) {
        timed_plan(static_cast<int>(i) + 1);
        return;
      }
    }
  }

  // The hold of the at-rest rule (cart under cart_speed_mps, swing under swing_m, both for
  // hold_after_s, the swing measured without the inclinometer's bias), or the start-up hold.
  std::optional<bool> at_rest() const override { return holding_; }

  void reset(const State& x) override {
    drive_mpc_->reset();
    stop_mpc_->reset();
    stopping_ = false;
    bias_plan_.reset();
    reset_loop(x);
  }
  void reset_loop(const State& x) override {
    pid_.reset(x[kCartVel], x[kCartVel]);
    at_rest_.reset();
    bias_tick_.reset();
    pressed_since_reset_ = false;
    holding_ = false;
    tick_disturbance_n_ = 0.0;
    disturbance_ff_n_ = 0.0;
    last_force_n_ = 0.0;
  }

 private:
  // The plans condensed again for the observed rope once it has moved far enough from the one
  // they were built for (MPC thread; condensing allocates, which this thread may).
  void adapt_to_rope() {
    // A hoisted rope needs none: the plans rebuild themselves each period.
    if (plan_rope(config_) == PlanRope::kHoisted) return;
    if (!config_.antisway.adapt_rope_length || observed_rope_m_ <= 0.0) return;
    const double rope_m = plan_rope_m();
    if (std::abs(observed_rope_m_ - rope_m) <= config_.antisway.rope_update_share * rope_m) {
      return;
    }
    plan_config_.mpc.model.rope_length_m = observed_rope_m_;
    drive_mpc_ = std::make_unique<PlanMpc>(plan_config_.mpc, PlanRope::kFixed);
    stop_mpc_ = std::make_unique<PlanMpc>(stopping_config(plan_config_), PlanRope::kFixed);
    // The timed stop's plans (one per terminal step, up to N_P of them) are condensed again one
    // at a time, after each plan (after_plan) or when a stop first needs one (timed_plan): all
    // at once here took longer than an MPC period (27 ms for the 3 m rope's 145). A stop in
    // progress keeps its end time.
  }

  // The rope the driving and stopping plans are condensed for (MPC thread); with a hoist the
  // configured one, as each plan rebuilds itself for the rope of the period.
  double plan_rope_m() const { return plan_config_.mpc.model.rope_length_m; }

  // The rope of this period: with a hoist as measured (the configured one until it is), else the
  // one the plans are condensed for, at rest.
  RopeMotion plan_rope_motion() const {
    if (plan_rope(config_) == PlanRope::kFixed) return RopeMotion{plan_rope_m(), 0.0, 0.0};
    return RopeMotion{observed_rope_m_ > 0.0 ? observed_rope_m_ : plan_rope_m(),
                      observed_rope_speed_mps_, 0.0};
  }

  // The model the plans run on this period.
  CraneParams plan_model() const {
    CraneParams m = plan_config_.mpc.model;
    m.rope_length_m = plan_rope_motion().length_m;
    return m;
  }

  // That plan if it is condensed for the plan's rope, else nullptr.
  const PlanMpc* current_timed_plan(int k) const {
    const auto i = static_cast<std::size_t>(k - 1);
    return timed_stop_rope_m_[i] == plan_rope_m() ? timed_stop_[i].get() : nullptr;
  }

  // The timed stop's plan with its terminal at step k, condensed for the plan's rope.
  PlanMpc& timed_plan(int k) {
    const auto i = static_cast<std::size_t>(k - 1);
    if (timed_stop_rope_m_[i] != plan_rope_m()) {
      timed_stop_[i] = timed_stop_plan(plan_config_, k);
      timed_stop_rope_m_[i] = plan_rope_m();
    }
    return *timed_stop_[i];
  }

  // The release-triggered stop's length in MPC periods (0: none), from the state at the release.
  int stop_steps(const State& x) const {
    if (timed_stop_.empty()) return 0;
    if (config_.antisway.stop_time_periods > 0.0) {
      return mpc_periods(config_,
                         config_.antisway.stop_time_periods * pendulum_period_s(plan_model()));
    }
    const CraneParams model = plan_model();
    const double cancelled_n =
        config_.antisway.compensate_disturbance
            ? std::abs(disturbance_feedforward_n(plan_disturbance_n_, force_limit_n_,
                                                 config_.antisway.disturbance_share_max))
            : 0.0;
    const double stop_s = planned_stop_time_s(
        StopTimeInput{.speed_mps = x[kCartVel],
                      .force_limit_n = force_limit_n_,
                      .force_used_n = cancelled_n,
                      .total_mass_kg = model.cart_mass_kg + model.payload_mass_kg,
                      .wn_rad_s = pendulum_mode(model).natural_frequency_rad_s,
                      .force_share = config_.antisway.stop_force_share});
    return mpc_periods(config_, stop_s);
  }

  // The state with the estimated inclinometer bias taken out of theta (this thread's estimate,
  // updated with this sample first).
  State without_bias(const State& x, ThetaBiasEstimator& bias) const {
    if (!config_.antisway.estimate_theta_bias) return x;
    State y = x;
    y[kTheta] -= bias.update(x[kCartVel], x[kTheta], x[kThetaDot]);
    y[kThetaDot] -= bias.rate_bias_rad_s();
    return y;
  }

  SchemeConfig config_;
  std::unique_ptr<PlanMpc> drive_mpc_;
  std::unique_ptr<PlanMpc> stop_mpc_;
  std::vector<std::unique_ptr<PlanMpc>> timed_stop_;  // element k: terminal at step k + 1
  std::vector<double> timed_stop_rope_m_;             // the rope each was condensed for
  SchemeConfig plan_config_;                          // config_ with the plans' rope (MPC thread)
  double observed_rope_m_ = 0.0;                      // the latest estimate given (MPC thread)
  double observed_rope_speed_mps_ = 0.0;              // the hoist's, > 0 pays out (MPC thread)
  bool stopping_ = false;                             // MPC thread only
  int plans_since_release_ = 0;
  int stop_steps_ = 0;               // this stop's length in MPC periods (may exceed N_P)
  double plan_disturbance_n_ = 0.0;  // the estimator's unmodelled force (MPC thread)
  Pid pid_;                          // RT thread only from here on
  AtRestDetector at_rest_;
  double tick_rope_m_;  // the configured rope, or the hoist's (observe_rope_length_for_tick)
  double natural_frequency_rad_s_;
  double force_limit_n_;
  double disturbance_filter_;        // low-pass gain per PID period
  double tick_disturbance_n_ = 0.0;  // the low-passed estimate
  double disturbance_ff_n_ = 0.0;
  double last_force_n_ = 0.0;
  ThetaBiasEstimator bias_plan_;  // MPC thread
  ThetaBiasEstimator bias_tick_;  // RT thread
  double held_bias_rad_ = 0.0;    // the bias while holding (RT thread)
  double held_rate_bias_rad_s_ = 0.0;
  bool pressed_since_reset_ = false;
  bool holding_ = false;
};

}  // namespace

std::unique_ptr<ControllerScheme> make_antisway_scheme(const SchemeConfig& config) {
  return std::make_unique<AntiswayScheme>(config);
}

}  // namespace antisway::control
