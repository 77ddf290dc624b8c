// The antisway scheme's settings (SchemeConfig::antisway): what it adds to MPC-PID.
// Contract: plain values in SI units (N, s, m, rad) with their defaults; read once when the
// scheme is built (make_antisway_scheme). No behaviour here.
#pragma once

#include "control/at_rest.hpp"

namespace antisway::control {

// What the antisway scheme adds to MPC-PID (SchemeConfig::antisway; the other schemes ignore it).
struct AntiswayConfig {
  // Cancel the estimator's unmodelled force d (friction, pushes, model error) in the 1 kHz loop,
  // so that the MPC's plan acts on the crane its model describes. Without an estimator d is 0.
  bool compensate_disturbance = true;
  // The cancelled force is limited to this share of the force limit: a wrong estimate (a sensor
  // fault the estimator follows) cannot take more of the drive than this.
  double disturbance_share_max = 0.5;
  // Low-pass time constant on d before it is cancelled; <= 0: the velocity loop's 1 / wc.
  double disturbance_filter_s = 0.0;
  // While stopping (operator reference 0) the plan weighs the load's swing energy, written as the
  // payload speed it makes at the bottom of the swing (l theta_dot and l wn theta), this many
  // times a payload-speed error: lambda_1 = q l^2, lambda_theta = q (l wn)^2. q = 1: swing and
  // speed are one energy. Larger q (3, 10, 100 in the suite) scores better on the residual
  // swing only because the plan then avoids any swing by letting the cart coast: from 3 on some
  // cases, from 10 on nearly all, the cart never comes to rest after the release.
  double stop_swing_weight = 1.0;
  // The stopping plan's terminal penalty (OcpSettings::terminal_weight): at stop_terminal_share of
  // the prediction horizon, with stop_terminal_weight times N_P, i.e. the end state counts as much
  // as that many stages of the running cost.
  double stop_terminal_share = 1.0;
  double stop_terminal_weight = 1.0;
  // Release-triggered stop: at the release the stopping plan puts its terminal penalty
  // (timed_stop_weight N_P) at the release + the planned stop time and keeps it there (a
  // shrinking horizon); after that the stopping plan above takes over. The stop time is
  // planned_stop_time_s (control/swing_free_stop.hpp): the shortest swing-free stop from the
  // release speed with stop_force_share of the force limit less the cancelled unmodelled force,
  // at least a third of the pendulum period (a stop longer than the prediction horizon keeps its
  // terminal at the horizon's end until its own end comes within it). stop_time_periods > 0
  // replaces that rule by a fixed time (commissioning); timed_stop = false: none.
  bool timed_stop = true;
  double stop_force_share = 0.8;
  double stop_time_periods = 0.0;
  double timed_stop_weight = 10.0;
  // The velocity loop's gains (controller.tuning: auto sets them from AutoTuningRule's physical
  // bandwidth); kp <= 0: the scheme's PidConfig as given.
  double pid_kp = 0.0;
  double pid_ti_s = 0.0;
  // Subtract the inclinometer's slow bias (ThetaBiasEstimator: a mounting offset or a constant
  // push, judged over one pendulum period from the pendulum's equation of motion) from theta
  // before the plan, the velocity loop and the at-rest rule see it: a load at rest hangs at its
  // own mean angle, and a cart must not chase a constant reading after the release.
  bool estimate_theta_bias = true;
  // The largest bias accepted while the load swings or the cart brakes (a mounting tolerance;
  // 2 deg); once the load has hung quietly about its mean for a pendulum period the whole mean
  // is taken (ThetaBiasEstimator).
  double theta_bias_max_rad = 0.1;
  // Plan with the rope length found from the swing (RopeLengthEstimator, given to the scheme with
  // observe_rope_length_for_plan) once it differs from the plan's model by more than
  // rope_update_share: the MPC is condensed again for it (on the MPC thread). The velocity loop,
  // the at-rest rule and the bias estimator keep the configured rope.
  bool adapt_rope_length = true;
  double rope_update_share = 0.05;
  AtRestConfig at_rest;
};

}  // namespace antisway::control
