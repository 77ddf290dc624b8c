#include "control/theta_bias.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace antisway::control {

double theta_bias_from_window(const CraneParams& m, double window_s, double mean_theta_rad,
                              double delta_cart_velocity_mps, double delta_theta_dot_rad_s,
                              double delta_theta_rad) {
  const double l = m.rope_length_m;
  const double damping_term = m.rope_damping_nms_per_rad / (m.payload_mass_kg * l);
  const double mean_true_rad =
      -(delta_cart_velocity_mps + l * delta_theta_dot_rad_s + damping_term * delta_theta_rad) /
      (m.gravity_mps2 * window_s);
  return mean_theta_rad - mean_true_rad;
}

ThetaBiasEstimator::ThetaBiasEstimator(const CraneParams& model, double period_s, double window_s,
                                       double max_rad, double quiet_swing_m)
    : model_(model), window_s_(window_s), max_rad_(max_rad), quiet_swing_m_(quiet_swing_m) {
  if (!(period_s > 0.0) || !(window_s >= period_s) || !(max_rad >= 0.0) ||
      !std::isfinite(quiet_swing_m)) {
    throw std::invalid_argument(
        "theta bias: period > 0, window >= period and the bias limit >= 0 are required");
  }
  n_ = std::max(1, static_cast<int>(std::lround(window_s / period_s)));
  window_s_ = n_ * period_s;  // the window the samples really span
  v_.assign(static_cast<std::size_t>(n_), 0.0);
  th_.assign(static_cast<std::size_t>(n_), 0.0);
  thd_.assign(static_cast<std::size_t>(n_), 0.0);
}

double ThetaBiasEstimator::update(double v, double th, double thd) {
  if (!std::isfinite(v) || !std::isfinite(th) || !std::isfinite(thd)) return bias_rad_;
  const auto i = static_cast<std::size_t>(head_);
  // The oldest sample (n_ periods ago) is the one overwritten now.
  const double v_old = v_[i], th_old = th_[i], thd_old = thd_[i];
  sum_theta_ += th - th_old;
  sum_theta_dot_ += thd - thd_old;
  v_[i] = v;
  th_[i] = th;
  thd_[i] = thd;
  if (++head_ == n_) {
    head_ = 0;
    // Re-sum once per window so that rounding does not accumulate over hours.
    sum_theta_ = std::accumulate(th_.begin(), th_.end(), 0.0);
    sum_theta_dot_ = std::accumulate(thd_.begin(), thd_.end(), 0.0);
    if (!filled_) {
      filled_ = true;
      return bias_rad_;  // the first full window has no sample n_ periods older yet
    }
  }
  if (!filled_) return bias_rad_;
  const double b = theta_bias_from_window(model_, window_s_, sum_theta_ / n_, v - v_old,
                                          thd - thd_old, th - th_old);
  const double mean_th = sum_theta_ / n_;
  const double wn = 2.0 * std::numbers::pi / window_s_;
  const double rate_bias = sum_theta_dot_ / n_ - (th - th_old) / window_s_;
  const double about_mean_m =
      model_.rope_length_m * std::hypot(th - mean_th, (thd - sum_theta_dot_ / n_) / wn);
  quiet_samples_ = (quiet_swing_m_ > 0.0 && about_mean_m < quiet_swing_m_)
                       ? std::min(quiet_samples_ + 1, n_)
                       : 0;
  if (quiet()) {
    bias_rad_ = b;
    rate_bias_rad_s_ = rate_bias;
  } else {
    bias_rad_ = std::clamp(b, -max_rad_, max_rad_);
    const double max_rate = max_rad_ * wn;
    rate_bias_rad_s_ = std::clamp(rate_bias, -max_rate, max_rate);
  }
  return bias_rad_;
}

void ThetaBiasEstimator::reset() {
  std::fill(v_.begin(), v_.end(), 0.0);
  std::fill(th_.begin(), th_.end(), 0.0);
  std::fill(thd_.begin(), thd_.end(), 0.0);
  head_ = 0;
  filled_ = false;
  sum_theta_ = 0.0;
  sum_theta_dot_ = 0.0;
  bias_rad_ = 0.0;
  rate_bias_rad_s_ = 0.0;
  quiet_samples_ = 0;
}

}  // namespace antisway::control
