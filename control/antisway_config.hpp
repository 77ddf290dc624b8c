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
  // times a payload-speed error: lambda_1 = q l^2, lambda_theta = q (l wn)^2.
  double stop_swing_weight = 100.0;
  AtRestConfig at_rest;
};

}  // namespace antisway::control
