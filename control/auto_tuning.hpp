// controller.tuning: auto: the controller's gains, horizons and weights from the model, the limits
// and the two periods, by one fixed rule.
// Contract: SI units as named; a pure function, called once when the configuration is read
// (daemon/config, crane-scenario); never on the RT path.
#pragma once

#include "control/crane_params.hpp"

namespace antisway::control {

// What the tuning rule may look at: the controller's model, the limits, the operator speed alpha
// and the two periods. Nothing measured on the crane, nothing per case.
struct AutoTuningInput {
  CraneParams model;
  Limits limits;
  double reference_speed_mps = 1.0;  // alpha
  double pid_period_s = 0.001;
  double mpc_period_s = 0.024;
  // With a hoist, the longest rope it pays out (0: none): the prediction horizon covers its
  // period, the longest the plans will meet; everything else stays on the model's rope.
  double longest_rope_m = 0.0;
};

// The settings the rule derives (everything else stays as configured).
struct AutoTuning {
  // Velocity loop, ISA form.
  double kp = 0.0;  // N per (m/s)
  // The antisway scheme's velocity loop (AutoTuningRule's physical bandwidth), ISA form, PI.
  double antisway_bandwidth_rad_s = 0.0;
  double antisway_kp = 0.0;
  double antisway_ti_s = 0.0;
  double ti_s = 0.0;
  double td_s = 0.0;
  double derivative_filter_n = 0.0;
  // MPC horizons (in MPC periods) and weights of cost (7).
  int prediction_horizon = 0;
  int control_horizon = 0;
  double weight_sway_rate = 0.0;  // lambda_1, m^2
  double weight_force = 0.0;      // lambda_u, (m/s)^2 / N^2
  // Kalman filter: the unmodelled force.
  double force_noise_n = 0.0;
  double force_drift_n_per_sqrt_s = 0.0;
};

// The rule's dimensionless constants (README, "controller.tuning: auto").
struct AutoTuningRule {
  double bandwidth_periods = 0.0375;  // the stiff loops' wc = this / pid period (rad/s)
  // The antisway scheme's velocity-loop bandwidth, the smallest of three physical bounds:
  //  - bandwidth_pendulum_ratio wn (wn = sqrt(g / l)): a decade above the sway mode, the usual
  //    separation of an inner loop from the mode the outer loop (the MPC) shapes, so the cart
  //    follows the plan's velocity on the pendulum's time scale;
  //  - F_max / (M saturation_speed_share alpha): a speed error of that share of alpha already
  //    asks for the full force; a stiffer loop saturates the drive on ordinary errors;
  //  - sampling_share 2 pi / T_pid: far enough below the PID sampling rate for the discrete loop
  //    to behave as the continuous one.
  // The other schemes keep wc = 0.0375 / T_pid, tied to the sampling period alone: with this rule
  // instead, the ZV shaper's loop (no friction compensation) stuck longer on the 10 t crane
  // (swing after the stop 60 mm instead of under 10 mm on the 12 m rope) while the antisway
  // scheme, which cancels the friction, halved its force chatter at the same swing.
  double bandwidth_pendulum_ratio = 10.0;
  double saturation_speed_share = 0.1;
  double sampling_share = 0.05;
  double ti_wc = 10.0;  // ti = ti_wc / wc
  // td = td_wc / wc. 0: a PI loop. The paper's ratio (0.2) differentiates the measured velocity,
  // i.e. feeds back an acceleration that the drive's velocity signal carries only as noise: in the
  // suite it multiplied the force chatter of every velocity loop by about 10 on the 1 t and 10 t
  // cranes, and the swing and speed error got no better.
  double td_wc = 0.0;
  double derivative_filter_n = 20.0;      // N
  double horizon_periods = 1.0;           // N_P covers this many pendulum periods of the model
  double control_horizon_share = 0.2;     // N_C = this * N_P (at most kMaxControlHorizon)
  double sway_rate_weight = 1.0 / 225.0;  // lambda_1 / l^2  (l = g / wn^2)
  double force_weight = 1.5;              // lambda_u (F_max / alpha)^2
  double force_noise_share = 0.05;        // force_noise_n / F_max
  double force_drift_share = 3.0;         // force_drift_n_per_sqrt_s / F_max (1/sqrt(s))
};

// The rule:
//   wc = bandwidth_periods / T_pid,  kp = (m_C + m_p) wc,  ti = ti_wc / wc,  td =
//            td_wc / wc;
//   T_n = 2 pi sqrt(l / g),  N_P = ceil(horizon_periods T_n / T_mpc),
//   N_C = clamp(round(control_horizon_share N_P), 1, min(N_P, kMaxControlHorizon));
//   lambda_1 = sway_rate_weight l^2,  lambda_u = force_weight (alpha / F_max)^2,
//   F_max = min(force_max_n, -force_min_n);
//   force_noise_n = force_noise_share F_max,  force_drift = force_drift_share F_max.
// Pure; throws std::invalid_argument naming the input when it is not positive and finite.
// antisway:
//   wc_a = min(bandwidth_pendulum_ratio sqrt(g / l), F_max / (M saturation_speed_share alpha),
//              sampling_share 2 pi / T_pid),  antisway_kp = M wc_a,  antisway_ti = ti_wc / wc_a.
AutoTuning auto_tune(const AutoTuningInput& in, const AutoTuningRule& rule = AutoTuningRule{});

}  // namespace antisway::control
