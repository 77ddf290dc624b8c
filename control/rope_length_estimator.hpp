// The rope length from the swing itself (least squares on the filtered pendulum equation), for
// cranes without a hook-height sensor.
// Contract: m, m/s, rad, s; update() once per period on the RT thread (core::RtCycle), O(1), no
// allocation after construction, no I/O, threads or clocks.
#pragma once

#include <vector>

namespace antisway::control {

// The rope length (and so the pendulum frequency) from the swing itself, for cranes without a
// hook-height sensor. The pendulum's equation of motion (the linear model's second row, rope
// damping neglected: zeta ~ 0.001)
//   l th'' + g th + x'' = 0
// holds whatever drives the cart, and is linear in l. Both signals, the measured angle and the
// cart velocity, go through the same third-order low-pass H(s) = lambda^3 / (s + lambda)^3 (a
// state-variable filter), which gives th_f, th_f'' and x_f'' = (v_f)' without differentiating a
// noisy signal; a linear filter commutes with the linear equation, so
//   l th_f'' + c = -(g th_f + x_f'')
// holds for the filtered signals too, with c = g b for a constant inclinometer bias b. l and c
// follow by least squares with exponential forgetting. The filter's order keeps the sensor noise
// out of th_f'' (with the second order its noise would bias l by about 1 % on the paper's crane).
// No constant is fitted to a crane: lambda = 2 wn and the forgetting time of three periods come
// from the configured rope, the excitation threshold from a swing amplitude in metres. The cart
// velocity is delayed by the inclinometer's delay so that both describe the same instant.
// update() is O(1) and does not allocate (the delay line is sized at construction).
struct RopeLengthEstimatorConfig {
  double period_s = 0.001;  // update period
  double gravity_mps2 = 9.81;
  double nominal_length_m = 1.5;  // the configured rope
  // Estimates outside [min_length_factor, max_length_factor] x nominal are not reported.
  double min_length_factor = 0.25;
  double max_length_factor = 4.0;
  // A swing smaller than this (l th amplitude, equivalent RMS of th'') gives no estimate: the
  // sensor's quantisation and noise would decide it.
  double min_swing_m = 0.01;
  int theta_delay_samples = 0;  // the inclinometer's delay in update periods
};

class RopeLengthEstimator {
 public:
  // Throws std::invalid_argument naming the field for a non-positive period, gravity, nominal
  // length or swing, a negative delay or an empty length range.
  explicit RopeLengthEstimator(const RopeLengthEstimatorConfig& config);

  // One sample: the cart velocity (measured, m/s) and the inclinometer's angle (rad). Non-finite
  // samples are skipped (the filters keep their state).
  void update(double cart_velocity_mps, double theta_rad);

  // true once the swing was large enough over the forgetting time and the estimate lies in the
  // plausible range.
  bool valid() const { return valid_; }
  // The last valid estimate (the nominal length before the first). It is held while the swing
  // is too small to tell: a load at rest says nothing about its rope.
  double length_m() const { return length_m_; }
  bool has_estimate() const { return has_estimate_; }
  double natural_frequency_rad_s() const;
  void reset();

 private:
  void solve();

  RopeLengthEstimatorConfig config_;
  double lambda_ = 0.0;  // filter corner, rad/s
  double forget_ = 0.0;  // per-update weight of the past
  double min_excitation_ = 0.0;
  // Filter states: th_f, th_f', th_f'' and v_f, v_f', v_f''.
  double th_[3] = {0.0, 0.0, 0.0};
  double v_[3] = {0.0, 0.0, 0.0};
  std::vector<double> v_delay_;
  int delay_head_ = 0;
  int samples_ = 0;
  // Weighted sums of the regression phi = (th_f'', 1), y = -(g th_f + v_f').
  double s_aa_ = 0.0, s_a1_ = 0.0, s_11_ = 0.0, s_ay_ = 0.0, s_1y_ = 0.0;
  bool valid_ = false, has_estimate_ = false;
  double length_m_ = 0.0;
};

}  // namespace antisway::control
