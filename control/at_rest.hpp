// The at-rest rule: when the antisway scheme stops damping and holds the crane.
// Contract: metres, m/s, seconds; update() once per PID period from the RT thread's tick(); no
// allocation, I/O or clock (time is the number of updates times period_s).
#pragma once

namespace antisway::control {

// When the antisway scheme stops damping and holds: the cart at rest and the load hanging still,
// both for a while. Thresholds in physical units, so they mean the same on every crane.
struct AtRestConfig {
  double cart_speed_mps = 0.01;  // |cart velocity| below this counts as at rest
  double swing_m = 0.005;        // the load's swing amplitude below this counts as still
  double hold_after_s = 0.25;    // both must hold this long before the scheme holds
  // Holding ends when the swing grows past swing_m times this (hysteresis: no toggling at the
  // threshold with sensor noise) or when the operator presses a button.
  double release_swing_factor = 2.0;
};

// The load's swing amplitude from the pendulum's state: l sqrt(theta^2 + (theta_dot / wn)^2),
// the largest displacement the free pendulum reaches with this energy (exact for the linear mode).
double swing_amplitude_m(double rope_length_m, double natural_frequency_rad_s, double theta_rad,
                         double theta_dot_rad_s);

// The at-rest rule, one PID period at a time. No allocation; pure apart from its own timer.
class AtRestDetector {
 public:
  AtRestDetector(const AtRestConfig& config, double period_s);

  // One period: `driving` is true while the operator reference is not zero. Returns holding().
  bool update(bool driving, double cart_velocity_mps, double swing_amplitude_m);
  bool holding() const { return holding_; }
  void reset();

 private:
  AtRestConfig config_;
  double period_s_;
  double still_for_s_ = 0.0;
  bool holding_ = false;
};

}  // namespace antisway::control
