#pragma once
// Speed supervision that does not trust the scheme: the drive's measured cart velocity against the
// configured limits (limits.cart_velocity_min/max_mps) plus a stated margin
// (safety.overspeed_margin_mps). Above it for safety.overspeed_hold_s (a few samples, so that one
// noisy sample does not stop the crane) is a fault of its own, in every supervisor state that
// drives the cart; the supervisor's fault brings the drive down by its own quick stop. Also the
// last clamp: every velocity and force set-point that reaches the bus is clipped to the limits.
// Pure: no clock (time comes in), no allocation; texts are string literals.

#include <cstdint>

namespace antisway::core {

struct SpeedGuardConfig {
  double velocity_min_mps = -1.2;
  double velocity_max_mps = 1.2;
  double force_min_n = -1000.0;
  double force_max_n = 1000.0;
  double margin_mps = 0.1;
  double hold_s = 0.005;
};

class SpeedGuard {
 public:
  // Throws std::invalid_argument for min >= max, a negative margin or hold.
  explicit SpeedGuard(const SpeedGuardConfig& config);

  // Each tick with the drive's velocity actual (`fresh`: it answered this tick's SYNC). Returns
  // the fault's reason once, on the tick the speed has been above the limit + margin for hold_s.
  const char* check(std::int64_t now_ns, double velocity_mps, bool fresh);

  // Whether a velocity is beyond the limits + margin, i.e. would trip the guard.
  bool beyond_limit(double velocity_mps) const;
  // Whether a fault reset must wait for the cart to slow: beyond the limits themselves (or no
  // number). The margin is left for the enable: until the drive is in Operation enabled nothing
  // holds a pushed cart (a soak saw a reset accepted at 1.279 m/s under a 277 N push reach
  // 1.304 m/s in the 15 ms the enable took, beyond the 1.2 + 0.1 m/s the guard allows).
  bool too_fast_to_reset(double velocity_mps) const;

  // The set-point clipped to the limits; `clamped` set when it had to be.
  double clamp_velocity(double velocity_mps, bool& clamped) const;
  double clamp_force(double force_n, bool& clamped) const;

  // After the operator's fault reset: the next over-speed is a fault again.
  void rearm() {
    over_ = false;
    reported_ = false;
  }

  double worst_excess_mps() const { return worst_excess_mps_; }  // above limit + margin, so far
  const SpeedGuardConfig& config() const { return config_; }

 private:
  SpeedGuardConfig config_;
  bool over_ = false;
  bool reported_ = false;
  std::int64_t over_since_ns_ = 0;
  double worst_excess_mps_ = 0.0;
};

}  // namespace antisway::core
