#include "control/rope_length_estimator.hpp"

#include <cmath>
#include <stdexcept>

namespace antisway::control {

namespace {

constexpr double kPi = 3.14159265358979323846;

// One step of the state-variable filter lambda^3 / (s + lambda)^3 on y: z = (y_f, y_f', y_f'').
// Semi-implicit Euler, the highest derivative first, so that z[1] and z[2] are the exact
// differences of the states below them.
void filter_step(double z[3], double y, double lambda, double dt) {
  const double l2 = lambda * lambda;
  z[2] += dt * (l2 * lambda * (y - z[0]) - 3.0 * l2 * z[1] - 3.0 * lambda * z[2]);
  z[1] += dt * z[2];
  z[0] += dt * z[1];
}

}  // namespace

RopeLengthEstimator::RopeLengthEstimator(const RopeLengthEstimatorConfig& config)
    : config_(config) {
  if (!(config.period_s > 0.0)) {
    throw std::invalid_argument("RopeLengthEstimatorConfig.period_s must be > 0");
  }
  if (!(config.gravity_mps2 > 0.0)) {
    throw std::invalid_argument("RopeLengthEstimatorConfig.gravity_mps2 must be > 0");
  }
  if (!(config.nominal_length_m > 0.0)) {
    throw std::invalid_argument("RopeLengthEstimatorConfig.nominal_length_m must be > 0");
  }
  if (!(config.min_swing_m > 0.0)) {
    throw std::invalid_argument("RopeLengthEstimatorConfig.min_swing_m must be > 0");
  }
  if (config.theta_delay_samples < 0) {
    throw std::invalid_argument("RopeLengthEstimatorConfig.theta_delay_samples must be >= 0");
  }
  if (!(config.min_length_factor > 0.0 && config.max_length_factor > config.min_length_factor)) {
    throw std::invalid_argument(
        "RopeLengthEstimatorConfig: need 0 < min_length_factor < max_length_factor");
  }
  const double wn = std::sqrt(config.gravity_mps2 / config.nominal_length_m);
  lambda_ = 2.0 * wn;
  const double forgetting_time_s = 3.0 * 2.0 * kPi / wn;
  forget_ = std::exp(-config.period_s / forgetting_time_s);
  // A swing of amplitude A rad has th'' of RMS wn^2 A / sqrt(2).
  const double amplitude_rad = config.min_swing_m / config.nominal_length_m;
  min_excitation_ = 0.5 * std::pow(wn * wn * amplitude_rad, 2);
  v_delay_.assign(static_cast<std::size_t>(config.theta_delay_samples) + 1, 0.0);
  reset();
}

void RopeLengthEstimator::reset() {
  for (int i = 0; i < 3; ++i) th_[i] = v_[i] = 0.0;
  for (double& v : v_delay_) v = 0.0;
  delay_head_ = 0;
  samples_ = 0;
  s_aa_ = s_a1_ = s_11_ = s_ay_ = s_1y_ = 0.0;
  valid_ = has_estimate_ = false;
  length_m_ = config_.nominal_length_m;
}

double RopeLengthEstimator::natural_frequency_rad_s() const {
  return std::sqrt(config_.gravity_mps2 / length_m());
}

void RopeLengthEstimator::update(double cart_velocity_mps, double theta_rad) {
  if (!std::isfinite(cart_velocity_mps) || !std::isfinite(theta_rad)) return;
  // The velocity of the instant the angle was measured at.
  const auto n = static_cast<int>(v_delay_.size());
  v_delay_[static_cast<std::size_t>(delay_head_)] = cart_velocity_mps;
  delay_head_ = (delay_head_ + 1) % n;
  const double v = v_delay_[static_cast<std::size_t>(delay_head_)];
  if (samples_ == 0) {
    // Start the filters at rest on the first sample instead of stepping them from zero.
    th_[0] = theta_rad;
    v_[0] = v;
  }
  filter_step(th_, theta_rad, lambda_, config_.period_s);
  filter_step(v_, v, lambda_, config_.period_s);
  // The delay line and the filters' start-up transient (5 time constants) are not data.
  const double settle_s = 5.0 / lambda_ + config_.period_s * config_.theta_delay_samples;
  if (static_cast<double>(samples_) * config_.period_s < settle_s) {
    ++samples_;
    return;
  }
  const double a = th_[2];
  const double y = -(config_.gravity_mps2 * th_[0] + v_[1]);
  s_aa_ = forget_ * s_aa_ + a * a;
  s_a1_ = forget_ * s_a1_ + a;
  s_11_ = forget_ * s_11_ + 1.0;
  s_ay_ = forget_ * s_ay_ + a * y;
  s_1y_ = forget_ * s_1y_ + y;
  solve();
}

void RopeLengthEstimator::solve() {
  valid_ = false;
  if (s_11_ <= 0.0 || s_aa_ / s_11_ < min_excitation_) return;
  const double det = s_aa_ * s_11_ - s_a1_ * s_a1_;
  if (!(det > 1e-9 * s_aa_ * s_11_)) return;
  const double l = (s_ay_ * s_11_ - s_a1_ * s_1y_) / det;
  if (!std::isfinite(l)) return;
  if (l < config_.min_length_factor * config_.nominal_length_m ||
      l > config_.max_length_factor * config_.nominal_length_m) {
    return;
  }
  length_m_ = l;
  valid_ = has_estimate_ = true;
}

}  // namespace antisway::control
