#include "control/antisway_scheme.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "control/pendulum_mode.hpp"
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

// One stopping plan per terminal step 1..K, K = the stop time in MPC periods (none if 0).
std::vector<std::unique_ptr<Mpc>> timed_stop_plans(const SchemeConfig& c) {
  std::vector<std::unique_ptr<Mpc>> plans;
  const double tn_s = 2.0 * std::numbers::pi / pendulum_mode(c.mpc.model).natural_frequency_rad_s;
  const int steps =
      static_cast<int>(std::ceil(c.antisway.stop_time_periods * tn_s / c.mpc.period_s));
  const MpcConfig base = stopping_config(c);
  for (int k = 1; k <= std::min(steps, base.prediction_horizon); ++k) {
    MpcConfig m = base;
    m.terminal_step = k;
    m.terminal_weight = c.antisway.timed_stop_weight * m.prediction_horizon;
    plans.push_back(std::make_unique<Mpc>(m));
  }
  return plans;
}

double pendulum_period_s(const SchemeConfig& c) {
  return 2.0 * std::numbers::pi / pendulum_mode(c.mpc.model).natural_frequency_rad_s;
}

// The swing about its own mean under which the load counts as hanging quietly: the at-rest rule's
// release threshold (a swing the hold tolerates).
double quiet_swing_m(const SchemeConfig& c) {
  return c.antisway.at_rest.swing_m * c.antisway.at_rest.release_swing_factor;
}

class AntiswayScheme final : public ControllerScheme {
 public:
  explicit AntiswayScheme(const SchemeConfig& c)
      : config_(c),
        drive_mpc_(std::make_unique<Mpc>(c.mpc)),
        stop_mpc_(std::make_unique<Mpc>(stopping_config(c))),
        timed_stop_(timed_stop_plans(c)),
        plan_rope_m_(c.mpc.model.rope_length_m),
        pid_(antisway_pid(c)),
        at_rest_(c.antisway.at_rest, c.pid.period_s),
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
        !(c.antisway.stop_time_periods >= 0.0) || !(c.antisway.timed_stop_weight >= 0.0) ||
        !(c.antisway.rope_update_share > 0.0)) {
      throw std::invalid_argument(
          "antisway: disturbance_share_max must be in [0, 1], stop_terminal_share in (0, 1], the "
          "weights and stop_time_periods >= 0, rope_update_share > 0");
    }
  }
  SchemeKind kind() const override { return SchemeKind::kAntisway; }
  bool uses_mpc() const override { return true; }

  void observe_disturbance_for_plan(double) override {}  // the plan is for the compensated crane
  void observe_rope_length_for_plan(double length_m) override {
    if (std::isfinite(length_m) && length_m > 0.0) observed_rope_m_ = length_m;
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
    if (w != 0.0) {
      stopping_ = false;
      return drive_mpc_->step(x, w, out);
    }
    if (!stopping_) {
      stop_mpc_->reset();
      plans_since_release_ = 0;
    }
    stopping_ = true;
    // Release-triggered stop: the plan whose terminal step falls at the stop time after the
    // release (shrinking horizon), then the stopping plan with its terminal at N_P.
    const int remaining = static_cast<int>(timed_stop_.size()) - plans_since_release_;
    ++plans_since_release_;
    if (remaining >= 1) {
      Mpc& m = *timed_stop_[static_cast<std::size_t>(remaining - 1)];
      if (remaining == static_cast<int>(timed_stop_.size())) m.reset();
      return m.step(x, 0.0, out);
    }
    return stop_mpc_->step(x, 0.0, out);
  }

  TickOutput tick(const State& x_measured, double w, const MpcPlan& plan, int substep) override {
    const State x = without_bias(x_measured, bias_tick_);
    const double swing_m = swing_amplitude_m(config_.mpc.model.rope_length_m,
                                             natural_frequency_rad_s_, x[kTheta], x[kThetaDot]);
    const bool was_holding = holding_;
    // After a start, until the operator's first press, the cart stays where it is while the
    // inclinometer's bias is unknown (one pendulum period): a constant reading cannot be told from
    // a swing before that, and the drive must not move on its own to "damp" it.
    if (w != 0.0) pressed_since_reset_ = true;
    const bool start_hold =
        config_.antisway.estimate_theta_bias && !pressed_since_reset_ && !bias_tick_.ready();
    const bool holding = at_rest_.update(w != 0.0, x[kCartVel], swing_m) || start_hold;
    holding_ = holding;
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
      if (!was_holding) pid_.reset(0.0, x[kCartVel], last_force_n_, disturbance_ff_n_);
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
    if (!config_.antisway.adapt_rope_length || observed_rope_m_ <= 0.0) return;
    if (std::abs(observed_rope_m_ - plan_rope_m_) <=
        config_.antisway.rope_update_share * plan_rope_m_) {
      return;
    }
    SchemeConfig c = config_;
    c.mpc.model.rope_length_m = observed_rope_m_;
    drive_mpc_ = std::make_unique<Mpc>(c.mpc);
    stop_mpc_ = std::make_unique<Mpc>(stopping_config(c));
    timed_stop_ = timed_stop_plans(c);
    plan_rope_m_ = observed_rope_m_;
    // A stop in progress continues on the new stopping plan from its cold start.
    plans_since_release_ = static_cast<int>(timed_stop_.size());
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
  std::unique_ptr<Mpc> drive_mpc_;
  std::unique_ptr<Mpc> stop_mpc_;
  std::vector<std::unique_ptr<Mpc>> timed_stop_;  // element k: terminal at step k + 1
  double plan_rope_m_;            // the rope the plans above were condensed for (MPC thread)
  double observed_rope_m_ = 0.0;  // the latest estimate given (MPC thread)
  bool stopping_ = false;         // MPC thread only
  int plans_since_release_ = 0;
  Pid pid_;  // RT thread only from here on
  AtRestDetector at_rest_;
  double natural_frequency_rad_s_;
  double force_limit_n_;
  double disturbance_filter_;        // low-pass gain per PID period
  double tick_disturbance_n_ = 0.0;  // the low-passed estimate
  double disturbance_ff_n_ = 0.0;
  double last_force_n_ = 0.0;
  ThetaBiasEstimator bias_plan_;  // MPC thread
  ThetaBiasEstimator bias_tick_;  // RT thread
  bool pressed_since_reset_ = false;
  bool holding_ = false;
};

}  // namespace

std::unique_ptr<ControllerScheme> make_antisway_scheme(const SchemeConfig& config) {
  return std::make_unique<AntiswayScheme>(config);
}

}  // namespace antisway::control
