// The inclinometer's slow bias (mounting offset, constant push), from the pendulum's own equation
// of motion over one pendulum period.
// Contract: rad, rad/s, m/s, s; ThetaBiasEstimator::update() once per period on the thread that
// owns it (the antisway scheme keeps one for tick() and one for plan()); ring buffers allocated
// at construction only; no I/O, threads or clocks.
#pragma once

#include <vector>

#include "control/crane_params.hpp"

namespace antisway::control {

// The inclinometer's slow bias (a mounting offset, or a constant push that makes the load hang
// off the vertical), estimated from the pendulum's own equation of motion. The linear model's
// second row, x'' + l th'' + g th = -(Cp / (mp l)) th', integrated over a window of length T gives
// the mean of the true angle from the motion alone:
//   <th_true> = -(dv + l dth' + (Cp / (mp l)) dth) / (g T),
// with dv, dth', dth the change of cart velocity, swing rate and angle over the window. A constant
// bias b leaves dth and dth' unchanged, so b = <th_meas> - <th_true>. Over one pendulum period the
// swing itself averages out and the estimate holds while the cart drives, brakes or stands still.
// No model constant is fitted: l, g, mp, Cp from the model, T its pendulum period. The estimate is
// limited to +-max_rad and is 0 until the first full window (a shorter window after a start would
// follow the Kalman filter's own start transient, which does not obey the pendulum's balance, and
// move the cart more at the start than no estimate does).
// The swing rate's estimate gets the same treatment by kinematics alone: the mean of the true
// th' over the window is dth / T, so its bias is <th'_est> - dth / T (an estimator that is fed a
// biased angle it cannot reconcile with its model keeps a constant th' error; limited to
// +-max_rad wn with wn = 2 pi / T).
// The limit guards the estimate while the load swings or the cart brakes, where a model error
// could make it wrong. Once the load has hung quietly about its own mean for a whole window (its
// swing about the window's means, l sqrt((th - <th>)^2 + ((th' - <th'>) / wn)^2), below
// quiet_swing_m all along), that mean is where the load hangs, whatever its size: then the
// estimate is used unlimited, so that no part of a large offset is left to drive the cart.
double theta_bias_from_window(const CraneParams& model, double window_s, double mean_theta_rad,
                              double delta_cart_velocity_mps, double delta_theta_dot_rad_s,
                              double delta_theta_rad);

class ThetaBiasEstimator {
 public:
  // period_s: the update period; window_s: the averaging window (one pendulum period). Allocates
  // its ring buffers here only. Throws std::invalid_argument on non-positive periods.
  // quiet_swing_m <= 0: always limited.
  ThetaBiasEstimator(const CraneParams& model, double period_s, double window_s, double max_rad,
                     double quiet_swing_m = 0.0);
  // One sample of the (estimated) cart velocity, angle and swing rate; returns bias_rad().
  double update(double cart_velocity_mps, double theta_rad, double theta_dot_rad_s);
  double bias_rad() const { return bias_rad_; }
  double rate_bias_rad_s() const { return rate_bias_rad_s_; }
  bool ready() const { return filled_; }
  bool quiet() const { return quiet_samples_ >= n_; }
  void reset();

 private:
  CraneParams model_;
  double window_s_;
  double max_rad_;
  double quiet_swing_m_;
  int quiet_samples_ = 0;  // consecutive quiet samples
  int n_;
  std::vector<double> v_, th_, thd_;  // the last n_ samples
  int head_ = 0;
  bool filled_ = false;
  double sum_theta_ = 0.0;
  double sum_theta_dot_ = 0.0;
  double bias_rad_ = 0.0;
  double rate_bias_rad_s_ = 0.0;
};

}  // namespace antisway::control
