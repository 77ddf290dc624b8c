#include "control/at_rest.hpp"

#include <cmath>
#include <stdexcept>

namespace antisway::control {

double swing_amplitude_m(double rope_length_m, double natural_frequency_rad_s, double theta_rad,
                         double theta_dot_rad_s) {
  const double rate_as_angle = theta_dot_rad_s / natural_frequency_rad_s;
  return rope_length_m * std::sqrt(theta_rad * theta_rad + rate_as_angle * rate_as_angle);
}

AtRestDetector::AtRestDetector(const AtRestConfig& config, double period_s)
    : config_(config), period_s_(period_s) {
  if (!(period_s > 0.0) || !(config.cart_speed_mps > 0.0) || !(config.swing_m > 0.0) ||
      !(config.hold_after_s >= 0.0) || !(config.release_swing_factor >= 1.0)) {
    throw std::invalid_argument(
        "at-rest rule: period, speed and swing thresholds must be > 0, hold time >= 0, release "
        "factor >= 1");
  }
}

bool AtRestDetector::update(bool driving, double cart_velocity_mps, double swing_amplitude_m) {
  if (driving || !std::isfinite(cart_velocity_mps) || !std::isfinite(swing_amplitude_m)) {
    reset();
    return holding_;
  }
  if (holding_) {
    // Once holding, only a swing that grows again (a push, a wrong estimate) resumes damping;
    // the cart's speed is not looked at because holding itself keeps it at rest.
    if (swing_amplitude_m > config_.swing_m * config_.release_swing_factor) reset();
    return holding_;
  }
  const bool still =
      std::abs(cart_velocity_mps) < config_.cart_speed_mps && swing_amplitude_m < config_.swing_m;
  still_for_s_ = still ? still_for_s_ + period_s_ : 0.0;
  // Half a period of slack so that hold_after_s = k periods holds on the k-th still period.
  holding_ = still && still_for_s_ >= config_.hold_after_s - 0.5 * period_s_;
  return holding_;
}

void AtRestDetector::reset() {
  still_for_s_ = 0.0;
  holding_ = false;
}

}  // namespace antisway::control
